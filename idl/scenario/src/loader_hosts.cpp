// The distributed blocks of a scenario: the hosts processes are placed on, the supervisor
// block, and the scripted faults (process faults on agents and the supervisor, network faults
// on hosts), each checked at its position in the text.
#include "loader_parts.hpp"

namespace convoy::scenario::loader {
namespace {

bool ValidHostName(const std::string& name) {
  if (name.empty() || name.size() > kMaxHostNameLength) return false;
  if (!(name[0] >= 'a' && name[0] <= 'z')) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
  });
}

bool ValidIpv4(const std::string& text) {
  int parts = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t dot = std::min(text.find('.', start), text.size());
    const std::string part = text.substr(start, dot - start);
    if (part.empty() || part.size() > 3 ||
        !std::all_of(part.begin(), part.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
        std::stoi(part) > 255) {
      return false;
    }
    ++parts;
    start = dot + 1;
    if (dot == text.size()) break;
  }
  return parts == 4;
}

}  // namespace

std::vector<HostConfig> ResolveHosts(const Node& root, const proto::Scenario& scenario,
                                     const std::vector<RobotConfig>& robots) {
  std::vector<HostConfig> hosts;
  if (scenario.host_size() == 0) return hosts;
  std::map<int, std::string> placed;  // robot id -> host
  int base_stations = 0;
  for (int i = 0; i < scenario.host_size(); ++i) {
    const proto::Host& m = scenario.host(i);
    const Node node = root.Child("host", i);
    if (!ValidHostName(m.name())) {
      node.Fail("name", "expected 1.." + std::to_string(kMaxHostNameLength) +
                            " of [a-z0-9-] starting with a letter, got \"" + m.name() + "\"");
    }
    for (const HostConfig& other : hosts) {
      if (other.name == m.name()) {
        node.Fail("name", "expected a name no other host has, got \"" + m.name() + "\" twice");
      }
    }
    if (!m.address().empty() && !ValidIpv4(m.address())) {
      node.Fail("address", "expected an IPv4 address (a.b.c.d), got \"" + m.address() + "\"");
    }
    HostConfig host;
    host.name = m.name();
    host.base_station = m.base_station();
    host.address = m.address();
    base_stations += host.base_station ? 1 : 0;
    for (int k = 0; k < m.robot_size(); ++k) {
      const int id = m.robot(k);
      const bool known = std::any_of(robots.begin(), robots.end(),
                                     [id](const RobotConfig& robot) { return robot.id == id; });
      if (!known) {
        node.Fail("robot", "expected the id of a robot in this scenario, got " + std::to_string(id),
                  k);
      }
      if (const auto it = placed.find(id); it != placed.end()) {
        node.Fail("robot",
                  "expected each robot on one host, got robot " + std::to_string(id) + " on \"" +
                      it->second + "\" and \"" + host.name + "\"",
                  k);
      }
      placed[id] = host.name;
      host.robot_ids.push_back(id);
    }
    hosts.push_back(std::move(host));
  }
  if (base_stations != 1) {
    root.Fail("host",
              "expected exactly one host with base_station: true (plant, supervisor, "
              "recorder, discovery server), got " +
                  std::to_string(base_stations));
  }
  for (const RobotConfig& robot : robots) {
    if (!placed.contains(robot.id)) {
      root.Fail("host", "expected every robot placed on a host, got robot " +
                            std::to_string(robot.id) + " on none");
    }
  }
  return hosts;
}

SupervisorConfig ResolveSupervisor(const proto::Scenario& scenario) {
  SupervisorConfig supervisor;
  supervisor.standby = scenario.supervisor().standby();
  return supervisor;
}

std::vector<Fault> ResolveFaults(const Node& root, const proto::Scenario& scenario,
                                 const std::vector<RobotConfig>& robots,
                                 const std::vector<HostConfig>& hosts, double duration_s) {
  auto known = [&](int id) {
    return std::any_of(robots.begin(), robots.end(),
                       [id](const RobotConfig& robot) { return robot.id == id; });
  };
  int root_id = 0;
  for (const RobotConfig& robot : robots) {
    if (robot.IsRoot()) root_id = robot.id;
  }
  std::vector<Fault> faults;
  for (int i = 0; i < scenario.fault_size(); ++i) {
    const proto::Fault& m = scenario.fault(i);
    const Node node = root.Child("fault", i);
    if (!(m.at_s() >= 0.0 && m.at_s() <= duration_s)) {
      node.Fail("at_s", "expected a time in [0, duration_s = " + Number(duration_s) + "] s, got " +
                            Number(m.at_s()) + " s");
    }
    Fault fault;
    fault.at_s = m.at_s();
    auto require_known = [&](const Node& where, std::string_view field, int id) {
      if (!known(id)) {
        where.Fail(field, "expected the id of a robot in this scenario, got " + std::to_string(id));
      }
    };
    // Network faults act on the scenario's hosts.
    auto require_hosts = [&](const Node& where) {
      if (hosts.empty()) {
        where.FailHere(
            "a network fault needs hosts: expected host blocks in the scenario, got "
            "none");
      }
    };
    auto host_names = [&](const Node& where, const pb::RepeatedPtrField<std::string>& names,
                          bool at_least_one) {
      std::vector<std::string> resolved;
      if (at_least_one && names.empty()) {
        where.Fail("host", "expected at least one host name, got none");
      }
      for (int k = 0; k < names.size(); ++k) {
        const bool exists = std::any_of(hosts.begin(), hosts.end(), [&](const HostConfig& host) {
          return host.name == names[k];
        });
        if (!exists) {
          where.Fail("host",
                     "expected the name of a host in this scenario, got \"" + names[k] + "\"", k);
        }
        resolved.push_back(names[k]);
      }
      return resolved;
    };
    switch (m.action_case()) {
      case proto::Fault::kKillAgent:
        require_known(node, "kill_agent", m.kill_agent());
        if (m.kill_agent() == root_id) {
          node.Fail("kill_agent", "killing the root leader (robot " + std::to_string(root_id) +
                                      ") is not supported yet: expected a follower's id, got " +
                                      std::to_string(root_id));
        }
        fault.kind = Fault::Kind::kKill;
        fault.robot_id = m.kill_agent();
        break;
      case proto::Fault::kStopAgent: {
        const Node stop = node.Child("stop_agent");
        require_known(stop, "robot_id", m.stop_agent().robot_id());
        RequirePositive(stop, "duration_s", m.stop_agent().duration_s(), "a duration");
        fault.kind = Fault::Kind::kStop;
        fault.robot_id = m.stop_agent().robot_id();
        fault.duration_s = m.stop_agent().duration_s();
        break;
      }
      case proto::Fault::kRestartAgent:
        require_known(node, "restart_agent", m.restart_agent());
        fault.kind = Fault::Kind::kRestart;
        fault.robot_id = m.restart_agent();
        break;
      case proto::Fault::kKillSupervisor:
        if (!m.kill_supervisor()) node.Fail("kill_supervisor", "expected true, got false");
        fault.kind = Fault::Kind::kKillSupervisor;
        break;
      case proto::Fault::kStopSupervisor:
        RequirePositive(node.Child("stop_supervisor"), "duration_s",
                        m.stop_supervisor().duration_s(), "a duration");
        fault.kind = Fault::Kind::kStopSupervisor;
        fault.duration_s = m.stop_supervisor().duration_s();
        break;
      case proto::Fault::kPartition: {
        const Node partition = node.Child("partition");
        require_hosts(partition);
        fault.kind = Fault::Kind::kPartition;
        fault.hosts = host_names(partition, m.partition().host(), true);
        if (fault.hosts.size() == hosts.size()) {
          partition.Fail("host",
                         "expected a proper subset of the hosts (the rest stay connected), "
                         "got all " +
                             std::to_string(hosts.size()));
        }
        RequirePositive(partition, "duration_s", m.partition().duration_s(), "a duration");
        fault.duration_s = m.partition().duration_s();
        break;
      }
      case proto::Fault::kPacketLoss: {
        const Node loss = node.Child("packet_loss");
        require_hosts(loss);
        fault.kind = Fault::Kind::kPacketLoss;
        fault.hosts = host_names(loss, m.packet_loss().host(), false);
        const double percent = m.packet_loss().percent();
        if (!(percent > 0.0 && percent <= 100.0)) {
          loss.Fail("percent", "expected a percentage in (0, 100], got " + Number(percent));
        }
        fault.loss_percent = percent;
        RequireNonNegative(loss, "duration_s", m.packet_loss().duration_s(), "a duration");
        fault.duration_s = m.packet_loss().duration_s();
        break;
      }
      case proto::Fault::kHostDown: {
        const Node down = node.Child("host_down");
        require_hosts(down);
        fault.kind = Fault::Kind::kHostDown;
        pb::RepeatedPtrField<std::string> one;
        one.Add()->assign(m.host_down().host());
        if (m.host_down().host().empty()) down.Fail("host", "expected a host name, got none");
        fault.hosts = host_names(down, one, true);
        const HostConfig* host = nullptr;
        for (const HostConfig& candidate : hosts) {
          if (candidate.name == fault.hosts[0]) host = &candidate;
        }
        if (host->base_station) {
          down.Fail("host", "expected a robot host (the base station runs the plant), got \"" +
                                host->name + "\"");
        }
        for (int id : host->robot_ids) {
          if (id == root_id) {
            down.Fail("host", "host \"" + host->name + "\" runs the root leader (robot " +
                                  std::to_string(root_id) +
                                  "), whose loss is not supported yet: expected a follower's host");
          }
        }
        if (m.host_down().has_restart_at_s()) {
          const double restart = m.host_down().restart_at_s();
          if (!(restart > m.at_s() && restart <= duration_s)) {
            down.Fail("restart_at_s", "expected a time in (at_s = " + Number(m.at_s()) +
                                          ", duration_s = " + Number(duration_s) + "] s, got " +
                                          Number(restart) + " s");
          }
          fault.restart_at_s = restart;
        }
        break;
      }
      case proto::Fault::ACTION_NOT_SET:
        node.FailHere(
            "expected one of kill_agent, stop_agent, restart_agent, kill_supervisor, "
            "stop_supervisor, partition, packet_loss or host_down, got none");
    }
    faults.push_back(fault);
  }
  return faults;
}

}  // namespace convoy::scenario::loader
