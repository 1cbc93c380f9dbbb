#include "convoy/supervisor/supervisor_app.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "convoy/convert/wire.hpp"
#include "supervisor_edge.hpp"

namespace convoy::supervisor {
namespace {

constexpr std::size_t kRecentRequests = 1024;
// Inputs queued for the loop at most. Beyond, a sample (status, command, assignment, event) is
// dropped and counted: statuses repeat, convoy ctl repeats its command, assignments are
// re-sent. Liveliness and deadline changes (a few per robot) are always queued. Bounds the
// memory a flood of samples can take while the loop is behind.
constexpr std::size_t kMaxQueuedInputs = 4096;
// command_rejected events at most this many a second: each answers the command's sender, but
// a flood of bad commands must not become a flood of events (the recorder writes each one and
// summary.json lists them). The rest are counted in the next rejection that goes out.
constexpr int kMaxRejectionEventsPerS = 10;
// The event writer's history (convoy_event_writer: KEEP_LAST 4096), which a fresh participant's
// event writer gets again after a rejoin.
constexpr std::size_t kEventHistoryDepth = 4096;
// Rejoining (secured, see supervisor_app.hpp): a handshake with the plant pending this long is
// stuck; checked this often; at most this many rejoins a run. The replaced participant goes
// kRetireAfterS after the fresh one matched as many peers, kRetireAtLatestS after the rejoin at
// the latest (the recorder's and the agents' figures: a secured handshake takes about a second).
constexpr char kPlantParticipant[] = "convoy-plant";
constexpr double kStuckHandshakeS = 3.0;
constexpr double kPeerCheckPeriodS = 0.5;
constexpr int kMaxRejoins = 3;
constexpr double kRetireAfterS = 0.3;
constexpr double kRetireAtLatestS = 10.0;

std::string SimTimeText(std::int64_t sim_time_ns) {
  if (sim_time_ns < 0) return "t_sim=-";
  char text[48];
  std::snprintf(text, sizeof text, "t_sim=%.3f s", static_cast<double>(sim_time_ns) * 1e-9);
  return text;
}

const char* CommandName(msg::CommandKind kind) {
  switch (kind) {
    case msg::COMMAND_SET_FORMATION:
      return "set-formation";
    case msg::COMMAND_REMOVE_ROBOT:
      return "remove";
    case msg::COMMAND_REINSERT_ROBOT:
      return "reinsert";
  }
  return "unknown-command";
}

}  // namespace

FormationPlan PlanFromScenario(const scenario::Scenario& scenario) {
  std::vector<ConfiguredRobot> robots;
  for (int id : scenario.TopologicalOrder()) {
    const scenario::RobotConfig& robot = scenario.Robot(id);
    robots.push_back(ConfiguredRobot{robot.id, robot.leader_id, robot.formation});
  }
  return FormationPlan(std::move(robots), scenario.leader_trajectory);
}

namespace {

HealthConfig HealthConfigOf(const SupervisorOptions& options) {
  HealthConfig config;
  config.startup_grace_s = options.startup_grace_s;
  config.rejoin_hold_s = options.rejoin_hold_s;
  config.lease_s = dds::kStatusLivelinessLeaseMs * 1e-3;
  config.stall_threshold_s = options.stall_threshold_s;
  config.recovered_grace_s = options.recovered_grace_s;
  config.admit_after_run_start = options.admit_after_run_start;
  return config;
}

ResendConfig ResendConfigOf(const SupervisorOptions& options) {
  ResendConfig config;
  config.grace_s = options.resend_grace_s;
  config.interval_s = options.resend_interval_s;
  return config;
}

}  // namespace

SupervisorApp::SupervisorApp(const scenario::Scenario& scenario, SupervisorOptions options,
                             std::ostream& log)
    : options_(std::move(options)),
      log_(log),
      monitor_(PlanFromScenario(scenario), HealthConfigOf(options_), NowS()),
      resender_(ResendConfigOf(options_)) {
  if (!(options_.recovery_window_s >= 0.0) || !(options_.idle_period_s > 0.0)) {
    throw std::invalid_argument("supervisor: recovery_window_s: expected >= 0, got " +
                                std::to_string(options_.recovery_window_s) +
                                "; idle_period_s: expected > 0, got " +
                                std::to_string(options_.idle_period_s));
  }
  epoch_ = monitor_.plan().epoch();
  for (const scenario::RobotConfig& robot : scenario.robots) {
    robot_ids_.push_back(static_cast<dds::RobotId>(robot.id));
  }
  edge_ = JoinDomain();
}

std::unique_ptr<SupervisorEdge> SupervisorApp::JoinDomain() {
  auto edge = std::make_unique<SupervisorEdge>();
  edge->participant = std::make_unique<dds::Participant>(
      dds::ParticipantConfigFor(options_, options_.participant_name));
  dds::WriterOptions assignment_options;
  assignment_options.ownership_strength =
      options_.standby ? dds::kStandbyAssignmentStrength : dds::kPrimaryAssignmentStrength;
  edge->assignment_writer =
      std::make_unique<dds::Writer<msg::Assignment>>(*edge->participant, assignment_options);
  edge->event_writer = std::make_unique<dds::Writer<msg::RunEvent>>(*edge->participant);
  {
    std::lock_guard lock(own_writers_mutex_);
    own_writers_.push_back(edge->assignment_writer->handle());
    own_writers_.push_back(edge->event_writer->handle());
  }

  dds::Reader<msg::PlantStatus>::Options plant_options;
  plant_options.on_sample = [this](const msg::PlantStatus& status, const dds::SampleMeta&) {
    sim_time_ns_ = status.stamp_ns();
    if (status.tick() >= 1) plant_started_ = true;  // tick 0 was stepped: every agent answered
    plant_finished_ = status.finished();  // a plant of a later run (finished false) ends it
  };
  edge->plant_status_reader =
      std::make_unique<dds::Reader<msg::PlantStatus>>(*edge->participant, std::move(plant_options));

  dds::Reader<msg::Command>::Options command_options;
  command_options.on_sample = [this](const msg::Command& command, const dds::SampleMeta&) {
    Push(command);
  };
  edge->command_reader =
      std::make_unique<dds::Reader<msg::Command>>(*edge->participant, std::move(command_options));

  dds::Reader<msg::AgentStatus>::Options status_options;
  status_options.on_sample = [this](const msg::AgentStatus& status, const dds::SampleMeta&) {
    const std::optional<domain::Role> role = convert::FromMsg(status.role());
    const std::optional<domain::AgentMode> mode = convert::FromMsg(status.mode());
    // An epoch no supervisor assigns (domain::kMaxAssignmentEpoch) is not adopted: the
    // formation on the bus must never leave the supervisors without an epoch above it.
    const bool epoch_known = role && status.assignment_epoch() <= domain::kMaxAssignmentEpoch;
    Push(StatusSeen{status.robot_id(), role.value_or(domain::Role::kOut),
                    static_cast<int>(status.leader_id()),
                    epoch_known ? status.assignment_epoch() : 0, role ? mode : std::nullopt});
  };
  status_options.on_liveliness_changed = [this](const dds::LivelinessChange& change) {
    if (change.robot_ids.empty()) return;  // a writer that never published a status
    Push(LivelinessInput{change.alive, change.robot_ids});
  };
  status_options.on_deadline_missed = [this](const dds::DeadlineMiss& miss) {
    if (miss.robot_id) Push(DeadlineInput{*miss.robot_id});
  };
  status_options.robot_ids = robot_ids_;  // each from its partition only
  edge->status_reader = std::make_unique<dds::Reader<msg::AgentStatus>>(*edge->participant,
                                                                        std::move(status_options));

  // Other supervisors' assignments (a restart's recovery, a standby's following) and the
  // liveliness of their writers (a standby's cue to take over). Ours, also a replaced
  // participant's, are not another supervisor's.
  dds::Reader<msg::Assignment>::Options assignment_reader_options;
  assignment_reader_options.on_sample = [this](const msg::Assignment& sample,
                                               const dds::SampleMeta& meta) {
    if (IsOwnWriter(meta.publication_handle)) return;
    std::string why;
    if (std::optional<domain::Assignment> assignment = convert::FromMsg(sample, &why)) {
      Push(AssignmentSeen{sample.robot_id(), std::move(*assignment), meta.publication_handle});
    }
  };
  assignment_reader_options.on_liveliness_changed = [this](const dds::LivelinessChange& change) {
    if (!IsOwnWriter(change.writer)) Push(AssignmentWriterLiveliness{change.writer, change.alive});
  };
  assignment_reader_options.accept_robot_ids = robot_ids_;  // no made-up robots' queued
  edge->assignment_reader = std::make_unique<dds::Reader<msg::Assignment>>(
      *edge->participant, std::move(assignment_reader_options));

  dds::Reader<msg::RunEvent>::Options event_reader_options;
  event_reader_options.on_sample = [this](const msg::RunEvent& event, const dds::SampleMeta& meta) {
    if (IsOwnWriter(meta.publication_handle) ||
        event.kind().to_string() != domain::ToString(domain::EventKind::kSupervisorTakeover)) {
      return;
    }
    const std::string detail = event.detail().to_string();
    const std::optional<std::uint64_t> epoch = DetailValue(detail, "epoch");
    if (epoch) Push(TakeoverSeen{static_cast<std::uint32_t>(*epoch), detail});
  };
  edge->event_reader = std::make_unique<dds::Reader<msg::RunEvent>>(
      *edge->participant, std::move(event_reader_options));
  return edge;
}

bool SupervisorApp::IsOwnWriter(const Handle_t& writer) const {
  std::lock_guard lock(own_writers_mutex_);
  return std::find(own_writers_.begin(), own_writers_.end(), writer) != own_writers_.end();
}

SupervisorApp::~SupervisorApp() {
  // Readers first: their callbacks push into the queue.
  if (retiring_) retiring_->StopReading();
  if (edge_) edge_->StopReading();
}

std::string SupervisorApp::RejoinCause(double now_s) {
  if (options_.test_rejoin_after_s > 0.0 && !test_rejoin_done_ &&
      now_s - monitor_.start_s() >= options_.test_rejoin_after_s) {
    test_rejoin_done_ = true;
    return "the test hook (test_rejoin_after_s)";
  }
  // Only while the plant was never heard: a handshake that got through once is not stuck.
  if (options_.keystore.empty() || rejoins_.load() >= kMaxRejoins || sim_time_ns_.load() >= 0 ||
      now_s < next_peer_check_s_) {
    return "";
  }
  next_peer_check_s_ = now_s + kPeerCheckPeriodS;
  if (dds::HandshakeStuck(edge_->participant->Peers(), kPlantParticipant, kStuckHandshakeS)) {
    return std::string("the plant was never heard, and the DDS Security handshake with '") +
           kPlantParticipant + "' is stuck";
  }
  return "";
}

void SupervisorApp::Rejoin(double now_s, const std::string& why) {
  const int rejoin = ++rejoins_;
  LogLine("supervisor: rejoining the domain with a fresh participant (" + std::to_string(rejoin) +
          " of at most " + std::to_string(kMaxRejoins) + "): " + why);
  std::unique_ptr<SupervisorEdge> fresh = JoinDomain();
  // The fresh writers' history is the replaced ones': every robot's assignment last written
  // (the same samples, equal content for an agent) and every event (the recorder drops the
  // ones it has by content).
  for (const auto& [robot_id, sample] : last_written_) fresh->assignment_writer->Write(sample);
  for (const msg::RunEvent& event : events_written_) fresh->event_writer->Write(event);
  retiring_.reset();  // an earlier one still retiring goes now
  retiring_ = std::move(edge_);
  edge_ = std::move(fresh);
  rejoined_at_s_ = now_s;
  taken_over_at_s_.reset();
}

void SupervisorApp::RetireWhenTakenOver(double now_s) {
  if (!retiring_) return;
  if (!taken_over_at_s_ && edge_->MatchesAsManyAs(*retiring_)) taken_over_at_s_ = now_s;
  const bool taken_over = taken_over_at_s_ && now_s - *taken_over_at_s_ >= kRetireAfterS;
  if (!taken_over && now_s - rejoined_at_s_ < kRetireAtLatestS) return;
  if (taken_over) {
    LogLine(
        "supervisor: the fresh participant took over (its readers and writers matched as many "
        "peers as the replaced one's); the replaced one leaves the domain");
  } else {
    LogLine("supervisor: " + std::to_string(static_cast<int>(kRetireAtLatestS)) +
            " s after the rejoin the fresh participant has not matched every peer the replaced "
            "one had; the replaced one leaves the domain anyway");
  }
  retiring_.reset();
  // Once more through the only writer left, now every reader's owner: a standby that took its
  // samples from the replaced writer follows this one before it misses the replaced one.
  for (const auto& [robot_id, sample] : last_written_) edge_->assignment_writer->Write(sample);
}

double SupervisorApp::NowS() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void SupervisorApp::Push(Input input) noexcept {
  const bool change = std::holds_alternative<LivelinessInput>(input) ||
                      std::holds_alternative<DeadlineInput>(input) ||
                      std::holds_alternative<AssignmentWriterLiveliness>(input);
  try {
    {
      std::lock_guard lock(queue_mutex_);
      if (!change && queue_.size() >= kMaxQueuedInputs) {
        ++dropped_inputs_;
        return;
      }
      queue_.push_back(std::move(input));
    }
    queue_cv_.notify_one();
  } catch (...) {
    // Out of memory on Fast DDS's thread: drop the input (a status repeats, liveliness too).
  }
}

void SupervisorApp::Stop() {
  stop_ = true;
  queue_cv_.notify_all();
}

void SupervisorApp::LogLine(const std::string& line) {
  log_ << "[" << SimTimeText(sim_time_ns_.load()) << "] " << line << std::endl;
}

void SupervisorApp::PublishAssignment(int robot_id) {
  const domain::Assignment assignment = monitor_.plan().AssignmentOf(robot_id);
  msg::Assignment sample;
  try {
    sample = convert::ToMsg(robot_id, assignment, /*time_origin_ns=*/0);
  } catch (const std::exception& error) {
    LogLine("error: robot " + std::to_string(robot_id) +
            ": assignment not published: " + error.what());
    return;
  }
  if (!WriteAssignment(sample)) {
    LogLine("error: robot " + std::to_string(robot_id) + ": Fast DDS refused the assignment");
    return;
  }
  resender_.OnPublished(robot_id, sample.epoch());
  last_written_[robot_id] = std::move(sample);
}

bool SupervisorApp::WriteAssignment(const msg::Assignment& sample) {
  // While a replaced participant retires, through both: a reader takes each robot's assignment
  // from one owner, and until it has matched the fresh writer that is the replaced one.
  if (retiring_) retiring_->assignment_writer->Write(sample);
  return edge_->assignment_writer->Write(sample);
}

void SupervisorApp::ResendLagging(double now_s) {
  for (const Resend& resend : resender_.Due(now_s)) {
    // The very sample written before (same epoch, same time origin): re-writing the keyed
    // sample is new data for Fast DDS, and equal content for the agent.
    const auto it = last_written_.find(resend.robot_id);
    if (it == last_written_.end() || it->second.epoch() != resend.epoch) continue;
    if (!WriteAssignment(it->second)) {
      LogLine("error: robot " + std::to_string(resend.robot_id) +
              ": Fast DDS refused the assignment re-send");
      continue;
    }
    PublishEvent(
        SupervisorEvent{domain::EventKind::kAssignmentResent, resend.robot_id, resend.Describe()});
  }
}

void SupervisorApp::PublishEvent(const SupervisorEvent& event) {
  std::string detail = event.detail;
  if (event.kind == domain::EventKind::kCommandRejected) {
    const double now_s = NowS();
    if (now_s - rejection_window_start_s_ >= 1.0) {
      rejection_window_start_s_ = now_s;
      rejections_in_window_ = 0;
    }
    if (rejections_in_window_ >= kMaxRejectionEventsPerS) {
      ++rejections_without_event_;
      return;
    }
    ++rejections_in_window_;
    if (rejections_without_event_ > 0) {
      detail += " (and " + std::to_string(rejections_without_event_) +
                " more commands rejected before it without an event of their own: at most " +
                std::to_string(kMaxRejectionEventsPerS) + " a second)";
      rejections_without_event_ = 0;
    }
  }
  msg::RunEvent sample;
  sample.stamp_ns(sim_time_ns_.load());
  sample.kind(domain::ToString(event.kind));
  sample.robot_id(static_cast<std::uint32_t>(event.robot_id));
  sample.detail(detail);
  if (!edge_->event_writer->Write(sample))
    LogLine(std::string("error: Fast DDS refused the event ") + domain::ToString(event.kind));
  events_written_.push_back(std::move(sample));
  if (events_written_.size() > kEventHistoryDepth) events_written_.pop_front();
  std::ostringstream line;
  if (event.kind == domain::EventKind::kCommandRejected) line << "error: ";
  line << domain::ToString(event.kind);
  if (event.robot_id != 0) line << " robot " << event.robot_id;
  line << ": " << detail;
  if (event.kind == domain::EventKind::kRechained)
    line << " (epoch " << monitor_.plan().epoch() << ")";
  LogLine(line.str());
}

void SupervisorApp::Apply(const HealthOutcome& outcome) {
  // Assignments before events: who sees a "command" or "rechained" event finds the new epoch.
  for (int robot_id : outcome.publish) PublishAssignment(robot_id);
  epoch_ = monitor_.plan().epoch();
  for (const SupervisorEvent& event : outcome.events) PublishEvent(event);
}

void SupervisorApp::Know(const KnownAssignment& known) {
  auto [it, inserted] = known_.try_emplace(known.robot_id, known);
  if (inserted) return;
  const std::uint32_t have = it->second.assignment.epoch;
  // The newest epoch wins; at the same epoch an Assignment sample (formation known) does.
  if (known.assignment.epoch > have ||
      (known.assignment.epoch == have && known.formation_known && !it->second.formation_known)) {
    it->second = known;
  }
}

void SupervisorApp::Handle(const Input& input, double now_s) {
  const bool active = mode_.load() == Mode::kActive;
  if (const auto* seen = std::get_if<StatusSeen>(&input)) {
    const int id = static_cast<int>(seen->robot_id);
    last_status_s_[id] = now_s;
    if (seen->mode && monitor_.plan().Knows(id)) {
      resender_.OnStatus(id, *seen->mode, seen->epoch, now_s);
    }
    if (seen->epoch > 0 && monitor_.plan().Knows(id)) {
      domain::Assignment assignment;
      assignment.role = seen->role;
      assignment.leader_id = seen->role == domain::Role::kFollower ? seen->leader_id : 0;
      assignment.epoch = seen->epoch;
      Know(KnownAssignment{id, assignment, /*formation_known=*/false});
    }
    if (active) Apply(monitor_.OnAlive(id, now_s));
  } else if (const auto* liveliness = std::get_if<LivelinessInput>(&input)) {
    if (!liveliness->alive) {
      for (dds::RobotId robot_id : liveliness->robot_ids) {
        resender_.OnSilent(static_cast<int>(robot_id));
      }
    }
    if (!active) return;  // a recovering or standby supervisor judges nobody
    for (dds::RobotId robot_id : liveliness->robot_ids) {
      const int id = static_cast<int>(robot_id);
      Apply(liveliness->alive ? monitor_.OnAlive(id, now_s)
                              : monitor_.OnLost(id, now_s, "status liveliness lost"));
    }
  } else if (const auto* deadline = std::get_if<DeadlineInput>(&input)) {
    const int id = static_cast<int>(deadline->robot_id);
    resender_.OnSilent(id);
    if (active && monitor_.health(id) == RobotHealth::kAlive) {
      Apply(monitor_.OnLost(id, now_s, "status deadline missed"));
    }
  } else if (const auto* command = std::get_if<msg::Command>(&input)) {
    if (active) HandleCommand(*command);  // the active supervisor answers
  } else if (const auto* assignment = std::get_if<AssignmentSeen>(&input)) {
    const int id = static_cast<int>(assignment->robot_id);
    if (!monitor_.plan().Knows(id)) return;
    Know(KnownAssignment{id, assignment->assignment, /*formation_known=*/true});
    if (followed_writer_ != assignment->writer) {
      followed_writer_ = assignment->writer;
      followed_writer_lost_ = false;
    }
    if (active && assignment->assignment.epoch > monitor_.plan().epoch()) {
      StepDown(now_s, "another supervisor's assignment of robot " + std::to_string(id) +
                          " has epoch " + std::to_string(assignment->assignment.epoch) +
                          ", above ours (" + std::to_string(monitor_.plan().epoch()) + ")");
    }
  } else if (const auto* writer = std::get_if<AssignmentWriterLiveliness>(&input)) {
    if (followed_writer_ == writer->writer) followed_writer_lost_ = !writer->alive;
  } else if (const auto* takeover = std::get_if<TakeoverSeen>(&input)) {
    if (active && takeover->epoch > monitor_.plan().epoch()) {
      StepDown(now_s, "another supervisor took over: " + takeover->detail);
    }
  }
}

void SupervisorApp::HandleCommand(const msg::Command& command_sample) {
  const msg::Command* command = &command_sample;
  const int id = static_cast<int>(command->target_robot_id());
  const std::uint64_t request_id = command->request_id();
  // convoy ctl repeats a request until it is answered: execute each request id once.
  if (std::find(recent_requests_.begin(), recent_requests_.end(), request_id) !=
      recent_requests_.end()) {
    return;
  }
  recent_requests_.push_back(request_id);
  if (recent_requests_.size() > kRecentRequests) recent_requests_.pop_front();
  switch (command->kind()) {
    case msg::COMMAND_SET_FORMATION: {
      std::string why;
      const std::optional<control::FormationReference> reference =
          convert::FromMsg(command->formation(), &why);
      if (!reference) {
        Apply(HealthOutcome{
            {},
            {SupervisorEvent{domain::EventKind::kCommandRejected, id,
                             CommandRejectedDetail(
                                 request_id, "set-formation robot " + std::to_string(id), why)}},
            {}});
      } else {
        Apply(monitor_.SetFormation(id, *reference, request_id));
      }
      break;
    }
    case msg::COMMAND_REMOVE_ROBOT:
      Apply(monitor_.Remove(id, request_id));
      break;
    case msg::COMMAND_REINSERT_ROBOT:
      Apply(monitor_.Reinsert(id, request_id));
      break;
    default:
      Apply(HealthOutcome{
          {},
          {SupervisorEvent{
              domain::EventKind::kCommandRejected, id,
              CommandRejectedDetail(request_id, CommandName(command->kind()),
                                    "unknown command kind " + std::to_string(command->kind()))}},
          {}});
      break;
  }
}

}  // namespace convoy::supervisor
