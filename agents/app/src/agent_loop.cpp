#include "convoy/agents/app/agent_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "convoy/control/trajectory.hpp"

namespace convoy::agents {
AgentLoop::AgentLoop(AgentParams params, AgentLoopConfig config)
    : config_((config.Validate(), std::move(config))),
      core_(params),
      brake_(std::move(params)),
      leader_wait_ns_(config_.EffectiveLeaderWaitNs()),
      watchdog_(config_.divergence, config_.step_s) {
  if (core_.params().robot_id != config_.robot_id) {
    throw std::invalid_argument(
        "agent loop: params.robot_id " + std::to_string(core_.params().robot_id) +
        " differs from config.robot_id " + std::to_string(config_.robot_id));
  }
}

bool AgentLoop::Watched() const {
  return has_assignment_ && core_.assignment().role != domain::Role::kOut;
}

AgentLoop::AssignResult AgentLoop::Assign(const domain::Assignment& assignment,
                                          std::int64_t time_origin_ns, std::int64_t now_ns) {
  if (has_assignment_ && assignment.epoch < core_.assignment().epoch) {
    ++status_.assignments_older_epoch;
    return AssignResult::kOlderEpoch;
  }
  const bool was_watched = Watched();
  const bool was_following = has_assignment_ && core_.assignment().role == domain::Role::kFollower;
  const int previous_leader = core_.assignment().leader_id;
  const bool new_epoch = !has_assignment_ || assignment.epoch > core_.assignment().epoch;
  const bool same_loop =
      has_assignment_ && assignment.role == core_.assignment().role &&
      (assignment.role != domain::Role::kFollower || assignment.leader_id == previous_leader);

  core_.Assign(assignment);  // resets the controller when the role or the leader changes
  if (!same_loop) {
    watchdog_.Reset();  // a new error signal
  } else if (new_epoch) {
    // The chain ahead changed (the supervisor gives the robots behind a re-chain the new
    // epoch): the leader's motion is about to swing as after a start.
    watchdog_.RestartSaturationTest();
  }
  has_assignment_ = true;
  time_origin_ns_ = time_origin_ns;

  if (!was_watched && Watched()) {
    own_ref_wall_ns_ = now_ns;  // the watchdog starts counting now
  }
  if (assignment.role == domain::Role::kFollower &&
      (!was_following || previous_leader != assignment.leader_id)) {
    leader_ = leader_prev_ = Latest{};  // another robot's pose: nothing to reuse
    leader_ref_wall_ns_ = now_ns;
    leader_gone_ = false;
  }
  if (status_.diverged && new_epoch) {
    // Divergence latches for its epoch: a new assignment (the supervisor re-chained, or took
    // the robot out and back) is a fresh start; the controller restarts from a reset state.
    status_.diverged = false;
    status_.divergence = DivergenceTrip{};
    watchdog_.Reset();
    if (status_.mode == domain::AgentMode::kSafeStop && !status_.own_pose_stale &&
        !status_.leader_pose_stale && !status_.drive_fault) {
      LeaveSafeStop();
    }
  }
  if (!Watched() || status_.mode == domain::AgentMode::kWaitingAssignment) {
    status_.mode = domain::AgentMode::kRunning;
    status_.own_pose_stale = status_.leader_pose_stale = false;
    brake_assigned_ = false;
  }
  if (status_.drive_fault && Watched()) EnterSafeStop(false, false);
  status_.role = assignment.role;
  status_.leader_id = assignment.role == domain::Role::kFollower ? assignment.leader_id : 0;
  status_.epoch = assignment.epoch;
  return AssignResult::kAccepted;
}

void AgentLoop::SetDriveFault(bool fault) {
  if (fault == status_.drive_fault) return;
  status_.drive_fault = fault;
  if (fault) {
    if (has_assignment_ && Watched()) EnterSafeStop(false, false);
  } else if (status_.mode == domain::AgentMode::kSafeStop && !status_.diverged &&
             !status_.own_pose_stale && !status_.leader_pose_stale) {
    LeaveSafeStop();
  }
}

std::vector<int> AgentLoop::PoseRobotIds() const {
  std::vector<int> ids{config_.robot_id};
  if (has_assignment_ && core_.assignment().role == domain::Role::kFollower &&
      core_.assignment().leader_id != config_.robot_id) {
    ids.push_back(core_.assignment().leader_id);
  }
  return ids;
}

PoseVerdict AgentLoop::Check(const PoseSample& sample) const {
  const control::Vec3& q = sample.q;
  if (std::isnan(q.x()) || std::isnan(q.y()) || std::isnan(q.z())) return PoseVerdict::kNan;
  if (std::isinf(q.x()) || std::isinf(q.y()) || std::isinf(q.z())) return PoseVerdict::kInf;
  if (!sample.valid || sample.tick > config_.max_tick ||
      std::abs(q.x()) > config_.max_abs_position_m ||
      std::abs(q.y()) > config_.max_abs_position_m || std::abs(q.z()) > config_.max_abs_angle_rad) {
    return PoseVerdict::kOutOfRange;
  }
  return PoseVerdict::kAccepted;
}

PoseVerdict AgentLoop::OnPose(const PoseSample& sample, std::int64_t now_ns) {
  if (!WantsPoseOf(sample.robot_id)) return PoseVerdict::kIgnored;
  const bool own = sample.robot_id == config_.robot_id;

  PoseVerdict verdict = Check(sample);
  if (verdict == PoseVerdict::kAccepted) {
    if (own) {
      if (!pending_ && answered_any_ && sample.tick == answered_tick_) {
        // The plant re-sent a tick already answered: answer again from the cache.
        own_.wall_ns = now_ns;
        republish_ = true;
        republish_wall_ns_ = now_ns;
        return PoseVerdict::kAccepted;
      }
      if (pending_ && sample.tick == own_.tick) {
        own_.wall_ns = now_ns;  // re-sent while its answer is still being decided
        ++status_.duplicates_pending;
        return PoseVerdict::kAccepted;
      }
      if ((answered_any_ && sample.tick < answered_tick_) ||
          (own_.has && sample.tick < own_.tick)) {
        verdict = PoseVerdict::kStale;
      } else {
        own_ = Latest{true, sample.tick, sample.stamp_ns, sample.q, now_ns, sample.applied_tau_nm};
        pending_ = true;
        pending_since_ns_ = now_ns;
        republish_ = false;
        return PoseVerdict::kAccepted;
      }
    } else {
      if (leader_.has && sample.tick < leader_.tick) {
        verdict = PoseVerdict::kStale;
      } else {
        // The two latest distinct ticks give the leader's velocity for extrapolation.
        if (leader_.has && sample.tick > leader_.tick) leader_prev_ = leader_;
        leader_ = Latest{true, sample.tick, sample.stamp_ns, sample.q, now_ns, std::nullopt};
        leader_gone_ = false;
        return PoseVerdict::kAccepted;
      }
    }
  }
  switch (verdict) {
    case PoseVerdict::kNan:
      ++status_.rejected.nan;
      break;
    case PoseVerdict::kInf:
      ++status_.rejected.inf;
      break;
    case PoseVerdict::kOutOfRange:
      ++status_.rejected.out_of_range;
      break;
    case PoseVerdict::kStale:
      ++status_.rejected.stale;
      break;
    case PoseVerdict::kAccepted:
    case PoseVerdict::kIgnored:
      break;
  }
  return verdict;
}

bool AgentLoop::OwnFresh(std::int64_t now_ns) const {
  if (own_.has && now_ns - own_.wall_ns <= config_.stale_ns) return true;
  return now_ns - own_ref_wall_ns_ <= config_.stale_ns;  // grace since the watch began
}

bool AgentLoop::LeaderFresh(std::int64_t now_ns) const {
  if (leader_.has && now_ns - leader_.wall_ns <= config_.stale_ns) return true;
  return now_ns - leader_ref_wall_ns_ <= config_.stale_ns;  // grace since this leader was set
}

void AgentLoop::EnterSafeStop(bool own_stale, bool leader_stale) {
  if (status_.mode != domain::AgentMode::kSafeStop) {
    status_.mode = domain::AgentMode::kSafeStop;
    ++status_.safe_stop_entries;
    brake_assigned_ = false;
  }
  status_.own_pose_stale = status_.own_pose_stale || own_stale;
  status_.leader_pose_stale = status_.leader_pose_stale || leader_stale;
}

void AgentLoop::LeaveSafeStop() {
  status_.mode = domain::AgentMode::kRunning;
  status_.own_pose_stale = status_.leader_pose_stale = false;
  brake_assigned_ = false;
  // A fresh controller: the estimates from before the outage describe another motion.
  RestartController();
}

void AgentLoop::RestartController() {
  const domain::Assignment assignment = core_.assignment();
  core_.Assign(domain::Assignment{});  // role out: the next Assign is a role change, which resets
  core_.Assign(assignment);
  watchdog_.Reset();
}

void AgentLoop::Record(const AgentStep& step, const LoopOutput& output) {
  status_.step_status = output.torques.step_status;
  status_.tick = output.torques.tick;
  status_.stamp_ns = own_.stamp_ns;
  status_.e = step.control.error;
  status_.e_hat2 = step.control.e_hat2;
  status_.z_hat = step.control.z_hat;
  status_.tau_nm = output.torques.tau_nm;
  status_.saturated = output.torques.saturated;
}

LoopOutput AgentLoop::AnswerPending(std::int64_t now_ns) {
  LoopOutput out;
  const domain::Role role = core_.assignment().role;
  AgentStep step;
  if (role == domain::Role::kOut) {
    out.torques = core_.Answer(own_.tick, nullptr);  // zero torque, no step
  } else {
    bool leader_ok = true;
    control::Vec3 leader_q = control::Vec3::Zero();
    if (role == domain::Role::kFollower) {
      if (leader_.has && leader_.tick >= own_.tick) {
        leader_q = leader_.q;  // the leader's pose of this tick
      } else if (!leader_gone_ && now_ns - pending_since_ns_ < leader_wait_ns_) {
        return out;  // wait for it (the plant publishes all poses of a tick back to back)
      } else if (leader_.has && now_ns - leader_.wall_ns <= config_.stale_ns) {
        leader_q = LeaderPoseFor(own_.tick);  // this tick's did not come: from the latest
      } else if (!leader_.has && now_ns - leader_ref_wall_ns_ <= config_.stale_ns) {
        return out;  // a new leader whose first pose has not come yet: wait (NextWakeNs)
      } else {
        leader_ok = false;
        leader_gone_ = true;  // do not wait for it again until it is back
      }
    }
    if (!leader_ok) {
      EnterSafeStop(false, true);
    } else if (status_.mode == domain::AgentMode::kSafeStop && !status_.diverged &&
               !status_.drive_fault) {
      LeaveSafeStop();
    }
    status_.own_pose_stale = false;  // an own pose just came
    CorrectAppliedTorque();
    BridgeGap();

    // In doubles: a forged stamp or time origin (INT64_MIN) must not overflow. Exact for sim
    // times below 2^53 ns (104 days), so the same bits as the integer difference.
    const double t_s =
        (static_cast<double>(own_.stamp_ns) - static_cast<double>(time_origin_ns_)) * 1e-9;
    if (status_.mode != domain::AgentMode::kSafeStop) {
      step = core_.Step(t_s, own_.q, leader_q, config_.step_s);
      if (step.control.status == control::StepStatus::kOk &&
          watchdog_.Update(role, step.control.error, step.control.z_hat, step.control.saturated)) {
        // The loop cannot hold: brake from this tick on, latched for the epoch.
        status_.diverged = true;
        status_.divergence = watchdog_.trip();
        EnterSafeStop(false, false);
      }
    }
    if (status_.mode == domain::AgentMode::kSafeStop) {
      if (!brake_assigned_) {
        // Hold the pose where braking began: the leader law towards a constant reference.
        domain::Assignment hold;
        hold.role = domain::Role::kLeader;
        hold.trajectory = control::Line{own_.q, control::Vec3::Zero()};
        hold.epoch = core_.assignment().epoch;
        brake_.Assign(domain::Assignment{});  // out first, so the next Assign resets the controller
        brake_.Assign(hold);
        brake_assigned_ = true;
      }
      step = brake_.Step(t_s, own_.q, own_.q, config_.step_s);
    }
    ++status_.steps;
    out.stepped = true;
    out.torques = core_.Answer(own_.tick, &step);  // the brake's step under the role in force
    out.torques.leader_pose = leader_q;
    if (status_.mode == domain::AgentMode::kSafeStop) {
      // The brake tracks the hold pose, but the answer reports the assignment in force (its
      // role): with the assignment's reference, and the leader's pose last seen, the plant and
      // the recorder measure how far braking left the robot from its formation or trajectory.
      out.torques.reference = core_.ReferenceAt(t_s);
      out.torques.leader_pose = leader_.has ? leader_.q : control::Vec3::Zero();
    }
  }
  out.torques.pose = own_.q;
  out.publish = true;
  out.pose_wall_ns = own_.wall_ns;
  pending_ = false;
  answered_any_ = true;
  answered_tick_ = own_.tick;
  cached_ = out.torques;
  Record(step, out);
  return out;
}

LoopOutput AgentLoop::Poll(std::int64_t now_ns) {
  LoopOutput out;
  if (!has_assignment_) {
    status_.mode = domain::AgentMode::kWaitingAssignment;
    return out;
  }
  if (Watched()) {
    if (!OwnFresh(now_ns)) {
      // No measurement of this robot: nothing better than zero torque is possible.
      pending_ = false;
      republish_ = false;
      if (!status_.own_pose_stale) {
        EnterSafeStop(true, false);
        if (answered_any_) {
          out.publish = true;
          out.torques = core_.Answer(answered_tick_, nullptr);
          out.pose_wall_ns = now_ns;
          cached_ = out.torques;
          Record(AgentStep{}, out);
        }
      }
      // The pose source may restart its tick count: accept any tick once poses come back.
      own_ref_wall_ns_ = std::max(own_ref_wall_ns_, own_.has ? own_.wall_ns : own_ref_wall_ns_);
      own_.has = false;
      answered_any_ = false;
      return out;
    }
    if (core_.assignment().role == domain::Role::kFollower && !pending_ && !LeaderFresh(now_ns)) {
      EnterSafeStop(false, true);  // brakes at the next own pose
      if (leader_.has) {
        leader_ref_wall_ns_ = std::max(leader_ref_wall_ns_, leader_.wall_ns);
        leader_.has = false;  // its tick count may restart too
        leader_prev_.has = false;
      }
    }
  }
  if (pending_) {
    republish_ = false;
    if (!OwnFresh(now_ns)) {
      pending_ = false;  // (role out) too old to answer
      return out;
    }
    return AnswerPending(now_ns);
  }
  if (republish_) {
    republish_ = false;
    out.publish = true;
    out.duplicate = true;
    out.torques = cached_;
    out.pose_wall_ns = republish_wall_ns_;
    ++status_.duplicates_answered;
  }
  return out;
}

std::optional<std::int64_t> AgentLoop::NextWakeNs(std::int64_t now_ns) const {
  std::optional<std::int64_t> wake;
  const auto consider = [&](std::int64_t t) {
    if (t > now_ns && (!wake || t < *wake)) wake = t;
  };
  if (!has_assignment_) return wake;
  const bool following = core_.assignment().role == domain::Role::kFollower;
  if (pending_ && following) {
    if (!leader_gone_) consider(pending_since_ns_ + leader_wait_ns_);
    consider(leader_ref_wall_ns_ + config_.stale_ns + 1);
  }
  if (Watched()) {
    if (!status_.own_pose_stale) {
      consider(std::max(own_ref_wall_ns_, own_.has ? own_.wall_ns : own_ref_wall_ns_) +
               config_.stale_ns + 1);
    }
    if (following && !status_.leader_pose_stale) {
      consider(std::max(leader_ref_wall_ns_, leader_.has ? leader_.wall_ns : leader_ref_wall_ns_) +
               config_.stale_ns + 1);
    }
  }
  return wake;
}

}  // namespace convoy::agents
