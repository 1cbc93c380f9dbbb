#include "convoy/launcher/netns.hpp"

#include <signal.h>
#include <stdio.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;

constexpr char kNetnsDir[] = "/run/netns";
constexpr char kPartitionTable[] = "convoy_partition";
constexpr char kLossTable[] = "convoy_loss";

// Runs a shell command line (every word of ours is [a-z0-9./:-], so no quoting is needed);
// false with *error = the command and its output if it fails.
bool Run(const std::string& command, std::string* error) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) {
    *error = command + ": cannot start a shell";
    return false;
  }
  std::string output;
  char buffer[512];
  while (fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  const int status = pclose(pipe);
  if (status == 0) return true;
  while (!output.empty() && output.back() == '\n') output.pop_back();
  *error = "'" + command + "' failed" + (output.empty() ? std::string() : ": " + output);
  return false;
}

// Loads an nft rule set into namespace `netns` (through a file: nft -f).
bool LoadRules(const std::string& netns, const std::string& rules, std::string* error) {
  char path[] = "/tmp/convoy-nft-XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) {
    *error = std::string("cannot create a file in /tmp for nft rules: ") + std::strerror(errno);
    return false;
  }
  const bool written = write(fd, rules.data(), rules.size()) == static_cast<ssize_t>(rules.size());
  close(fd);
  const bool ok = written && Run("ip netns exec " + netns + " nft -f " + path, error);
  if (!written) *error = std::string("cannot write nft rules to ") + path;
  unlink(path);
  return ok;
}

// The table is declared, deleted and defined again: loading replaces an earlier version.
std::string ReplaceTable(const std::string& table, const std::string& body) {
  return "table inet " + table + "\ndelete table inet " + table + "\ntable inet " + table + " {\n" +
         body + "}\n";
}

std::string DeleteTable(const std::string& table) {
  return "table inet " + table + "\ndelete table inet " + table + "\n";
}

// The pid in a "convoy-<pid>-..." name; 0 if it has none.
pid_t PidOf(const std::string& netns) {
  const std::string prefix = kNetnsPrefix;
  if (netns.rfind(prefix, 0) != 0) return 0;
  const std::size_t dash = netns.find('-', prefix.size());
  if (dash == std::string::npos) return 0;
  const std::string digits = netns.substr(prefix.size(), dash - prefix.size());
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return 0;
  return static_cast<pid_t>(std::stol(digits));
}

// A convoy launcher with that pid is running.
bool LauncherAlive(pid_t pid) {
  std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
  std::string name;
  return comm && std::getline(comm, name) && name == "convoy";
}

}  // namespace

const NetnsHost& NetnsLayout::Host(const std::string& name) const {
  for (const NetnsHost& host : hosts) {
    if (host.name == name) return host;
  }
  throw std::out_of_range("no host \"" + name + "\" in this launch");
}

const NetnsHost& NetnsLayout::BaseStation() const {
  for (const NetnsHost& host : hosts) {
    if (host.base_station) return host;
  }
  throw std::out_of_range("no base station in this launch");
}

NetnsLayout MakeNetnsLayout(pid_t pid, std::uint32_t domain_id,
                            const std::vector<scenario::HostConfig>& hosts) {
  if (hosts.empty()) throw std::invalid_argument("a netns launch needs the scenario's hosts");
  if (hosts.size() > 250) throw std::invalid_argument("at most 250 hosts fit the test subnet");
  const std::string tag = std::string(kNetnsPrefix) + std::to_string(pid) + "-";
  const std::string net = "10.213." + std::to_string(domain_id) + ".";
  NetnsLayout layout;
  layout.switch_netns = tag + "switch";
  layout.uplink = "cvl" + std::to_string(pid);
  layout.launcher_address = net + "254";
  layout.subnet = net + "0/24";
  int next = 2;
  for (const scenario::HostConfig& host : hosts) {
    NetnsHost entry;
    entry.name = host.name;
    entry.netns = tag + host.name;
    entry.address = net + std::to_string(host.base_station ? 1 : next++);
    entry.port = "p-" + host.name;
    entry.base_station = host.base_station;
    layout.hosts.push_back(entry);
  }
  return layout;
}

std::string PartitionRules(const std::vector<std::string>& cut_off_from) {
  std::string set;
  for (const std::string& address : cut_off_from) set += (set.empty() ? "" : ", ") + address;
  std::string body =
      "  chain input { type filter hook input priority 0; policy accept; ip saddr { " + set +
      " } drop; }\n"
      "  chain output { type filter hook output priority 0; policy accept; ip daddr { " +
      set + " } drop; }\n";
  return ReplaceTable(kPartitionTable, body);
}

std::string LossRules(double percent, const std::string& launcher_address) {
  // numgen random mod 10000 < percent x 100: hundredths of a percent.
  const long threshold = std::lround(percent * 100.0);
  return ReplaceTable(kLossTable,
                      "  chain input { type filter hook input priority 0; policy accept; "
                      "iifname \"eth0\" ip saddr != " +
                          launcher_address + " numgen random mod 10000 < " +
                          std::to_string(threshold) + " drop; }\n");
}

std::string NetnsNetwork::NetnsPath(const std::string& netns) {
  return std::string(kNetnsDir) + "/" + netns;
}

NetnsNetwork::~NetnsNetwork() { Destroy(); }

bool NetnsNetwork::Create(std::string* error) {
  created_ = true;  // from the first step on, Destroy() has something to remove
  const std::string sw = layout_.switch_netns;
  std::vector<std::string> steps = {
      "ip netns add " + sw,
      "ip -n " + sw + " link set lo up",
      "ip -n " + sw + " link add br0 type bridge",
      "ip -n " + sw + " link set br0 up",
  };
  for (const NetnsHost& host : layout_.hosts) {
    steps.push_back("ip netns add " + host.netns);
    steps.push_back("ip -n " + host.netns + " link set lo up");
    steps.push_back("ip -n " + sw + " link add " + host.port + " type veth peer name eth0 netns " +
                    host.netns);
    steps.push_back("ip -n " + sw + " link set " + host.port + " master br0 up");
    steps.push_back("ip -n " + host.netns + " addr add " + host.address + "/24 dev eth0");
    steps.push_back("ip -n " + host.netns + " link set eth0 up");
  }
  steps.push_back("ip link add " + layout_.uplink + " type veth peer name up0 netns " + sw);
  steps.push_back("ip -n " + sw + " link set up0 master br0 up");
  steps.push_back("ip addr add " + layout_.launcher_address + "/24 dev " + layout_.uplink);
  steps.push_back("ip link set " + layout_.uplink + " up");
  for (const std::string& step : steps) {
    if (!Run(step, error)) {
      Destroy();
      return false;
    }
  }
  return true;
}

void NetnsNetwork::Destroy() {
  if (!created_) return;
  created_ = false;
  std::string ignored;
  for (const NetnsHost& host : layout_.hosts) {
    if (fs::exists(NetnsPath(host.netns))) Run("ip netns delete " + host.netns, &ignored);
  }
  // The switch's veth ends go with it, and with them their peers (the uplink too).
  if (fs::exists(NetnsPath(layout_.switch_netns))) {
    Run("ip netns delete " + layout_.switch_netns, &ignored);
  }
  if (fs::exists("/sys/class/net/" + layout_.uplink)) {
    Run("ip link delete " + layout_.uplink, &ignored);
  }
}

bool NetnsNetwork::Partition(const std::vector<std::string>& hosts, std::string* error) {
  auto in_cut = [&](const std::string& name) {
    for (const std::string& cut : hosts) {
      if (cut == name) return true;
    }
    return false;
  };
  std::vector<std::string> outside;
  for (const NetnsHost& host : layout_.hosts) {
    if (!in_cut(host.name)) outside.push_back(host.address);
  }
  for (const std::string& name : hosts) {
    if (!LoadRules(layout_.Host(name).netns, PartitionRules(outside), error)) return false;
  }
  return true;
}

bool NetnsNetwork::Heal(const std::vector<std::string>& hosts, std::string* error) {
  for (const std::string& name : hosts) {
    if (!LoadRules(layout_.Host(name).netns, DeleteTable(kPartitionTable), error)) return false;
  }
  return true;
}

bool NetnsNetwork::StartLoss(const std::vector<std::string>& hosts, double percent,
                             std::string* error) {
  for (const NetnsHost& host : layout_.hosts) {
    bool chosen = hosts.empty();
    for (const std::string& name : hosts) chosen = chosen || name == host.name;
    if (chosen && !LoadRules(host.netns, LossRules(percent, layout_.launcher_address), error)) {
      return false;
    }
  }
  return true;
}

bool NetnsNetwork::EndLoss(const std::vector<std::string>& hosts, std::string* error) {
  for (const NetnsHost& host : layout_.hosts) {
    bool chosen = hosts.empty();
    for (const std::string& name : hosts) chosen = chosen || name == host.name;
    if (chosen && !LoadRules(host.netns, DeleteTable(kLossTable), error)) return false;
  }
  return true;
}

int CleanStaleNetworks(std::ostream& report) {
  std::error_code ec;
  if (!fs::is_directory(kNetnsDir, ec)) return 0;
  std::vector<std::string> stale;
  for (const fs::directory_entry& entry : fs::directory_iterator(kNetnsDir, ec)) {
    const std::string name = entry.path().filename().string();
    const pid_t pid = PidOf(name);
    if (pid > 0 && !LauncherAlive(pid)) stale.push_back(name);
  }
  std::string ignored;
  for (const std::string& name : stale) {
    // Its processes first: a namespace lives on while a process is in it.
    FILE* pids = popen(("ip netns pids " + name + " 2>/dev/null").c_str(), "r");
    if (pids != nullptr) {
      long pid = 0;
      while (fscanf(pids, "%ld", &pid) == 1) kill(static_cast<pid_t>(pid), SIGKILL);
      pclose(pids);
    }
    Run("ip netns delete " + name, &ignored);
    const pid_t owner = PidOf(name);
    if (fs::exists("/sys/class/net/cvl" + std::to_string(owner))) {
      Run("ip link delete cvl" + std::to_string(owner), &ignored);
    }
    report << "removed network namespace " << name << " of a launcher that is gone (pid " << owner
           << ")\n";
  }
  return static_cast<int>(stale.size());
}

std::string NetnsPrerequisites() {
  std::string missing;
  if (geteuid() != 0) missing += "root (network namespaces and nft rules need it; run as root)";
  std::string ignored;
  if (!Run("command -v ip", &ignored)) {
    missing += (missing.empty() ? "" : "; ") + std::string("the ip command (Debian: iproute2)");
  }
  if (!Run("command -v nft", &ignored)) {
    missing += (missing.empty() ? "" : "; ") + std::string("the nft command (Debian: nftables)");
  }
  return missing;
}

}  // namespace convoy::launcher
