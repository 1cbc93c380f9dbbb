#include "convoy/supervisor/ctl.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "convoy/convert/wire.hpp"
#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/edge.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/health_monitor.hpp"

namespace convoy::supervisor {
namespace {

using Clock = std::chrono::steady_clock;
using domain::ExitCode;
using namespace std::chrono_literals;

std::chrono::milliseconds Ms(double seconds) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::max(0.0, seconds) * 1000.0));
}

dds::ParticipantConfig ParticipantConfigOf(const CtlOptions& options) {
  return dds::ParticipantConfigFor(options, "convoy-ctl");
}

// The text of a wire enum value, "?" for a value out of range (a corrupt or newer sender).
template <class WireEnum>
const char* WireText(WireEnum value) {
  const auto domain_value = convert::FromMsg(value);
  return domain_value ? domain::ToString(*domain_value) : "?";
}

std::string AssignmentText(const msg::Assignment& assignment) {
  std::string text = "robot " + std::to_string(assignment.robot_id()) + ": ";
  if (assignment.role() == msg::ROLE_FOLLOWER) {
    char formation[96];
    std::snprintf(formation, sizeof formation, " (d %.3g m, alpha %.3g rad, theta %.3g rad)",
                  assignment.formation().d_m(), assignment.formation().alpha_rad(),
                  assignment.formation().theta_rad());
    text += "follower of " + std::to_string(assignment.leader_id()) + formation;
  } else {
    text += WireText(assignment.role());
  }
  return text + ", epoch " + std::to_string(assignment.epoch());
}

// Where a robot's status stands, as this client sees it.
struct StatusSeen {
  Clock::time_point last_sample;
  bool liveliness_lost = false;
};

int CtlListImpl(const CtlOptions& options, std::ostream& out) {
  dds::Participant participant(ParticipantConfigOf(options));
  std::mutex seen_mutex;
  std::map<dds::RobotId, StatusSeen> seen;
  dds::Reader<msg::AgentStatus>::Options status_options;
  status_options.on_sample = [&](const msg::AgentStatus& status, const dds::SampleMeta&) {
    std::lock_guard lock(seen_mutex);
    seen[status.robot_id()] = StatusSeen{Clock::now(), false};
  };
  status_options.on_liveliness_changed = [&](const dds::LivelinessChange& change) {
    if (change.alive) return;
    std::lock_guard lock(seen_mutex);
    for (dds::RobotId id : change.robot_ids) seen[id].liveliness_lost = true;
  };
  dds::Reader<msg::Assignment> assignments(participant);
  dds::Reader<msg::AgentStatus> statuses(participant, std::move(status_options));
  // Discovery first (a participant created right after another one of the same process was
  // deleted can take seconds to be matched), then listen_s of samples.
  // Each reader on its own: under load the status stream can match well before the
  // supervisor's (transient-local) assignments arrive, and a list without roles misleads.
  const bool assignments_matched = dds::WaitUntilMatched([&] { return assignments.MatchedCount(); },
                                                         1, Ms(4.0 * options.listen_s));
  dds::WaitUntilMatched([&] { return statuses.MatchedCount(); }, 1, Ms(4.0 * options.listen_s));
  std::this_thread::sleep_for(Ms(options.listen_s));
  if (!assignments_matched) {
    out << "note: no supervisor (assignment writer) seen on domain " << options.domain_id
        << ": roles are unknown\n";
  }

  std::set<dds::RobotId> ids;
  for (dds::RobotId id : assignments.Keys()) ids.insert(id);
  for (dds::RobotId id : statuses.Keys()) ids.insert(id);
  if (ids.empty()) {
    out << "no agent status and no assignment seen on domain " << options.domain_id << " within "
        << options.listen_s << " s\n";
    return ExitCode::kRunFailed;
  }
  char line[256];
  std::snprintf(line, sizeof line, "%6s %-9s %6s %6s %-9s %-6s %10s %10s  %s\n", "robot", "role",
                "leader", "epoch", "mode", "state", "tick", "|e|", "rejected nan/inf/range/stale");
  out << line;
  const Clock::time_point now = Clock::now();
  for (dds::RobotId id : ids) {
    std::string role = "-", leader = "-", epoch = "-", mode = "-", state = "silent", tick = "-",
                error = "-", rejected = "-";
    if (std::optional<msg::Assignment> assignment = assignments.Latest(id)) {
      role = WireText(assignment->role());
      if (assignment->role() == msg::ROLE_FOLLOWER)
        leader = std::to_string(assignment->leader_id());
      epoch = std::to_string(assignment->epoch());
    }
    if (std::optional<msg::AgentStatus> status = statuses.Latest(id)) {
      mode = WireText(status->mode());
      tick = std::to_string(status->tick());
      const auto& e = status->e();
      char text[32];
      std::snprintf(text, sizeof text, "%.4g", std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]));
      error = text;
      rejected = std::to_string(status->rejected_nan_count()) + "/" +
                 std::to_string(status->rejected_inf_count()) + "/" +
                 std::to_string(status->rejected_out_of_range_count()) + "/" +
                 std::to_string(status->rejected_stale_count());
      std::lock_guard lock(seen_mutex);
      const StatusSeen& s = seen[id];
      const bool recent = now - s.last_sample < std::chrono::milliseconds(dds::kStatusDeadlineMs);
      state = recent && !s.liveliness_lost ? "alive" : "lost";
    }
    std::snprintf(line, sizeof line, "%6u %-9s %6s %6s %-9s %-6s %10s %10s  %s\n", id, role.c_str(),
                  leader.c_str(), epoch.c_str(), mode.c_str(), state.c_str(), tick.c_str(),
                  error.c_str(), rejected.c_str());
    out << line;
  }
  return ExitCode::kOk;
}

std::uint64_t NewRequestId() {
  std::random_device device;
  std::mt19937_64 rng((static_cast<std::uint64_t>(device()) << 32) ^ device() ^
                      static_cast<std::uint64_t>(Clock::now().time_since_epoch().count()));
  return rng() >> 1;  // positive as a signed 64-bit number too
}

// What the supervisor assigned is not yet what the robots do: each robot's own status says
// which epoch is in force. Waits until every assigned robot reports its new epoch (or one
// after it that the supervisor assigned too), or after `listen` until only silent robots are
// left, at most `timeout`, and prints one line per robot. A robot that reports another epoch did
// not apply it (exit 1): on plain DDS that is how an assignment forged by another participant
// shows. A robot that reports nothing (its agent not running) cannot confirm, which is said but is
// no failure: removing a dead robot is what the command is for.
int ConfirmApplied(const std::vector<msg::Assignment>& assigned,
                   dds::Reader<msg::Assignment>& assignments,
                   dds::Reader<msg::AgentStatus>& statuses, Clock::duration listen,
                   Clock::duration timeout, std::ostream& out) {
  enum class Outcome { kApplied, kSilent, kOther };
  auto outcome_of = [&](const msg::Assignment& assignment, std::uint32_t& reported) {
    const std::optional<msg::AgentStatus> status = statuses.Latest(assignment.robot_id());
    if (!status) return Outcome::kSilent;
    reported = status->assignment_epoch();
    if (reported == assignment.epoch()) return Outcome::kApplied;
    const std::optional<msg::Assignment> later = assignments.Latest(assignment.robot_id());
    const bool assigned_later =
        reported > assignment.epoch() && later && later->epoch() == reported;
    return assigned_later ? Outcome::kApplied : Outcome::kOther;
  };
  auto done = [&](bool silent_is_done) {
    std::uint32_t reported = 0;
    return std::all_of(assigned.begin(), assigned.end(), [&](const msg::Assignment& assignment) {
      const Outcome outcome = outcome_of(assignment, reported);
      return outcome == Outcome::kApplied || (silent_is_done && outcome == Outcome::kSilent);
    });
  };
  const Clock::time_point start = Clock::now();
  while (!done(Clock::now() - start >= listen) && Clock::now() - start < timeout) {
    std::this_thread::sleep_for(5ms);
  }
  int not_applied = 0;
  for (const msg::Assignment& assignment : assigned) {
    std::uint32_t reported = 0;
    const Outcome outcome = outcome_of(assignment, reported);
    out << "  robot " << assignment.robot_id() << ": ";
    if (outcome == Outcome::kApplied) {
      out << "applied (its status reports epoch " << reported << ")\n";
    } else if (outcome == Outcome::kSilent) {
      out << "no status heard from its agent: cannot confirm that it applied epoch "
          << assignment.epoch() << "\n";
    } else {
      ++not_applied;
      out << "NOT applied: its status reports epoch " << reported << ", not " << assignment.epoch();
      if (reported > assignment.epoch()) {
        out << " (an assignment the supervisor did not issue is in force: on plain DDS any "
               "participant can write one; a --secure convoy refuses it)";
      }
      out << "\n";
    }
  }
  if (not_applied > 0) {
    out << not_applied << " robot(s) did not apply the supervisor's assignment\n";
    return ExitCode::kRunFailed;
  }
  return ExitCode::kOk;
}

// Sends one command and waits for the supervisor's answer (see ctl.hpp).
int SendCommand(const CtlOptions& options, msg::Command command, std::ostream& out) {
  command.request_id(NewRequestId());
  const std::string prefix = "request=" + std::to_string(command.request_id()) + " ";
  const auto timeout = Ms(4.0 * options.listen_s);

  dds::Participant participant(ParticipantConfigOf(options));
  std::mutex answer_mutex;
  std::optional<msg::RunEvent> answer;
  dds::Reader<msg::RunEvent>::Options event_options;
  event_options.on_sample = [&](const msg::RunEvent& event, const dds::SampleMeta&) {
    const std::optional<domain::EventKind> kind =
        domain::EventKindFromString(event.kind().to_string());
    if (kind != domain::EventKind::kCommand && kind != domain::EventKind::kCommandRejected) return;
    if (event.detail().to_string().rfind(prefix, 0) != 0) return;
    std::lock_guard lock(answer_mutex);
    if (!answer) answer = event;
  };
  dds::Reader<msg::Assignment> assignments(participant);
  dds::Reader<msg::AgentStatus> statuses(participant);
  dds::Reader<msg::RunEvent> events(participant, std::move(event_options));
  dds::Writer<msg::Command> commands(participant);
  if (!commands.WaitForMatched(1, timeout) || !events.WaitForMatched(1, timeout)) {
    out << "no supervisor found on domain " << options.domain_id << " within "
        << 4.0 * options.listen_s << " s\n";
    return ExitCode::kRunFailed;
  }
  auto get_answer = [&]() -> std::optional<msg::RunEvent> {
    std::lock_guard lock(answer_mutex);
    return answer;
  };
  // Commands are volatile: a write racing the last step of discovery may not reach the
  // supervisor, so the same request is repeated until answered (the supervisor executes a
  // request id once).
  const Clock::time_point deadline = Clock::now() + timeout;
  std::optional<msg::RunEvent> reply;
  while (!(reply = get_answer()) && Clock::now() < deadline) {
    if (!commands.Write(command)) {
      out << "Fast DDS refused to send the command\n";
      return ExitCode::kRunFailed;
    }
    const Clock::time_point resend = std::min(deadline, Clock::now() + 1s);
    while (!get_answer() && Clock::now() < resend) std::this_thread::sleep_for(5ms);
  }
  if (!reply) {
    out << "no answer from the supervisor within " << 4.0 * options.listen_s << " s\n";
    return ExitCode::kRunFailed;
  }
  const std::string detail = reply->detail().to_string();
  if (domain::EventKindFromString(reply->kind().to_string()) ==
      domain::EventKind::kCommandRejected) {
    out << "rejected: " << detail << "\n";
    return ExitCode::kRunFailed;
  }
  out << "accepted: " << detail << "\n";
  const std::optional<std::uint64_t> epoch = DetailValue(detail, "epoch");
  const std::optional<std::uint64_t> changed = DetailValue(detail, "changed");
  if (!epoch || !changed || *changed == 0) {
    out << "no assignment changed\n";
    return ExitCode::kOk;
  }
  // The assignments of the new epoch (published before the answer, on another writer).
  auto changed_assignments = [&] {
    std::vector<msg::Assignment> found;
    for (dds::RobotId id : assignments.Keys()) {
      std::optional<msg::Assignment> assignment = assignments.Latest(id);
      if (assignment && assignment->epoch() == *epoch) found.push_back(*assignment);
    }
    return found;
  };
  std::vector<msg::Assignment> found;
  while ((found = changed_assignments()).size() < *changed && Clock::now() < deadline + timeout) {
    std::this_thread::sleep_for(5ms);
  }
  std::sort(found.begin(), found.end(), [](const msg::Assignment& a, const msg::Assignment& b) {
    return a.robot_id() < b.robot_id();
  });
  for (const msg::Assignment& assignment : found) out << "  " << AssignmentText(assignment) << "\n";
  if (found.size() < *changed) {
    out << "only " << found.size() << " of " << *changed << " assignments of epoch " << *epoch
        << " seen\n";
    return ExitCode::kRunFailed;
  }
  return ConfirmApplied(found, assignments, statuses, Ms(options.listen_s), timeout, out);
}

template <typename Fn>
int Guarded(std::ostream& out, Fn&& fn) {
  try {
    return fn();
  } catch (const std::exception& error) {
    out << "convoy ctl: " << error.what() << "\n";
    return ExitCode::kRunFailed;
  }
}

msg::Command MakeCommand(int robot_id, msg::CommandKind kind) {
  msg::Command command;
  command.target_robot_id(static_cast<std::uint32_t>(robot_id));
  command.kind(kind);
  return command;
}

}  // namespace

int CtlList(const CtlOptions& options, std::ostream& out) {
  return Guarded(out, [&] { return CtlListImpl(options, out); });
}

int CtlSetFormation(const CtlOptions& options, int robot_id,
                    const control::FormationReference& reference, std::ostream& out) {
  return Guarded(out, [&] {
    msg::Command command = MakeCommand(robot_id, msg::COMMAND_SET_FORMATION);
    command.formation(convert::ToMsg(reference));
    return SendCommand(options, command, out);
  });
}

int CtlRemove(const CtlOptions& options, int robot_id, std::ostream& out) {
  return Guarded(out, [&] {
    return SendCommand(options, MakeCommand(robot_id, msg::COMMAND_REMOVE_ROBOT), out);
  });
}

int CtlReinsert(const CtlOptions& options, int robot_id, std::ostream& out) {
  return Guarded(out, [&] {
    return SendCommand(options, MakeCommand(robot_id, msg::COMMAND_REINSERT_ROBOT), out);
  });
}

CLI::App* AddCtlCommand(CLI::App& parent, int& exit_code) {
  struct State {
    CtlOptions options;
    dds::DdsOptions dds;
    std::string scenario_path;
    int robot_id = 0;
    control::FormationReference formation;
  };
  auto state = std::make_shared<State>();
  state->formation.offset = control::Vec3::Zero();

  CLI::App* ctl = parent.add_subcommand(
      "ctl",
      "Talk to a running convoy's supervisor over DDS: list the robots, remove or reinsert one,\n"
      "set a follower's formation reference.");
  ctl->require_subcommand(1);
  ctl->fallthrough();
  dds::AddDdsOptions(*ctl, state->dds, {"0, or --scenario's dds.domain_id", "convoy_default"});
  ctl->add_option("--scenario", state->scenario_path,
                  "take the DDS domain (dds.domain_id) and, without --keystore, the keystore "
                  "(security.keystore) from this scenario file")
      ->excludes("--domain");
  ctl->add_option("--listen-s", state->options.listen_s,
                  "discovery/listen time; commands wait up to 4x this for an answer")
      ->default_str("1.5")
      ->check(convoy::dds::FinitePositiveNumber());

  // The DDS options, with --scenario resolved into the domain id; false (exit code 2) if it
  // cannot be loaded.
  auto resolve = [state, &exit_code]() {
    state->options.domain_id = state->dds.DomainOr(0);
    state->options.profiles_file = state->dds.profiles_file;
    state->options.participant_profile = state->dds.participant_profile;
    state->options.discovery_server = state->dds.discovery_server;
    state->options.keystore = state->dds.keystore;
    state->options.host_local_user_data = state->dds.host_local;
    if (state->scenario_path.empty()) return true;
    try {
      const scenario::Scenario scenario = scenario::LoadScenario(state->scenario_path);
      state->options.domain_id = static_cast<std::uint32_t>(scenario.dds.domain_id);
      if (state->options.keystore.empty()) state->options.keystore = scenario.security.keystore;
      return true;
    } catch (const std::exception& error) {
      std::cerr << "convoy ctl: " << error.what() << "\n";
      exit_code = ExitCode::kBadInput;
      return false;
    }
  };

  CLI::App* list = ctl->add_subcommand("list", "list the robots seen in status and assignments");
  list->callback([state, resolve, &exit_code] {
    if (resolve()) exit_code = CtlList(state->options, std::cout);
  });

  CLI::App* remove = ctl->add_subcommand(
      "remove", "take a robot out of the convoy (it stays out, even alive, until reinserted)");
  remove->add_option("robot", state->robot_id, "robot id")->required();
  remove->callback([state, resolve, &exit_code] {
    if (resolve()) exit_code = CtlRemove(state->options, state->robot_id, std::cout);
  });

  CLI::App* reinsert = ctl->add_subcommand("reinsert", "put a removed robot back");
  reinsert->add_option("robot", state->robot_id, "robot id")->required();
  reinsert->callback([state, resolve, &exit_code] {
    if (resolve()) exit_code = CtlReinsert(state->options, state->robot_id, std::cout);
  });

  CLI::App* set_formation = ctl->add_subcommand(
      "set-formation",
      "set a follower's reference eta*(t) = offset + amplitude sin(omega t + phase) to its leader");
  control::FormationReference& f = state->formation;
  set_formation->add_option("robot", state->robot_id, "robot id")->required();
  set_formation->add_option("--d-m", f.offset[0], "distance to the leader")->required();
  set_formation->add_option("--alpha-rad", f.offset[1], "bearing angle")->required();
  set_formation->add_option("--theta-rad", f.offset[2], "relative heading (default 0)");
  set_formation->add_option("--amplitude-d-m", f.amplitude[0]);
  set_formation->add_option("--amplitude-alpha-rad", f.amplitude[1]);
  set_formation->add_option("--amplitude-theta-rad", f.amplitude[2]);
  set_formation->add_option("--omega-d-rad-s", f.omega_rad_s[0]);
  set_formation->add_option("--omega-alpha-rad-s", f.omega_rad_s[1]);
  set_formation->add_option("--omega-theta-rad-s", f.omega_rad_s[2]);
  set_formation->add_option("--phase-d-rad", f.phase_rad[0]);
  set_formation->add_option("--phase-alpha-rad", f.phase_rad[1]);
  set_formation->add_option("--phase-theta-rad", f.phase_rad[2]);
  set_formation->callback([state, resolve, &exit_code] {
    if (resolve()) {
      exit_code = CtlSetFormation(state->options, state->robot_id, state->formation, std::cout);
    }
  });
  return ctl;
}

}  // namespace convoy::supervisor
