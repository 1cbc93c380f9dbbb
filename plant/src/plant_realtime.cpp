// The real-time plant's ticks (PlantApp::Impl, plant_loop.hpp): the absolute wall-clock
// schedule with its stall rule (RealtimePacer), the zero-order hold of the latest torques, and
// the board-side torque timeout. Tick k publishes pose k when it is due and steps the world over
// [t_k, t_k+1] one period later with the answers to pose k that arrived meanwhile: the
// agents' torques act over the interval they were computed for, as in lockstep and as the
// agents' observers assume. (Stepping at once with the answers to pose k - 1 put a one-tick
// delay into every loop, which packet loss then excited into errors that grew down the chain.)
#include <time.h>

#include <cerrno>
#include <cstdio>

#include "convoy/control/omni_model.hpp"
#include "plant_loop.hpp"

namespace convoy::plant_app {

namespace {

using control::Vec3;
using domain::EventKind;

// Sleeps until `t` on the monotonic clock (std::chrono::steady_clock), as an absolute time: a
// late wake-up does not shift the next one.
void SleepUntil(Clock::time_point t) {
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
  if (ns <= 0) return;
  timespec at{};
  at.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  at.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
  }
}

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// Re-sends of the poses within a period, at 1/4, 2/4 and 3/4 of it (ResendPosesWithinTheTick).
// A netns or LAN round trip takes well under a quarter of the 10 ms period, and a follower
// waits up to 0.35 of a step for its leader's pose (AgentLoopConfig::
// real_time_leader_wait_fraction), so an answer to a re-sent pose still comes before the tick
// is due. Measured on distributed-10-loss (10 % loss at every host, so a pose or its answer is
// lost about a third of the time): see docs/architecture.md.
constexpr int kRealtimeResends = 3;

}  // namespace

void PlantApp::Impl::StartRealtime(Clock::time_point origin) {
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(scenario.step_s));
  pacer.emplace(RealtimePacer::ForPeriod(period));
  pacer->Start(1, origin);  // pose 1 goes out at origin, its answers are due a period later
}

void PlantApp::Impl::ResendPosesWithinTheTick(std::uint64_t k) {
  const Clock::duration period = pacer->Due(k + 1) - pacer->Due(k);
  for (int r = 1; r <= kRealtimeResends; ++r) {
    const Clock::time_point at = pacer->Due(k) + period * r / (kRealtimeResends + 1);
    if (Clock::now() >= at) continue;  // woke late: the remaining re-sends still get their turn
    SleepUntil(at);
    retry_list.clear();
    {
      std::lock_guard lock(mailbox.mutex);
      for (std::size_t i = 0; i < n; ++i) {
        if (mailbox.scheduler.out(i)) continue;
        // The first re-send is of every pose: a follower that got its own pose but lost its
        // leader's is still waiting for it (a fraction of a step) and has not answered yet,
        // or has answered and then answers again from its cache (a second chance for a lost
        // answer). The later ones are of the poses still unanswered.
        if (r > 1 && mailbox.has_latest[i] && mailbox.latest[i].tick >= k) continue;
        AddRetry(i);
      }
    }
    // Never hold the mutex while in DDS (intraprocess delivery calls back).
    edge->WritePoses(poses, retry_list);
    pose_resends += retry_list.size();
  }
}

Clock::time_point PlantApp::Impl::AwaitRealtimeTick(std::uint64_t k, std::int64_t stamp_ns) {
  ResendPosesWithinTheTick(k - 1);
  SleepUntil(pacer->Due(k));
  const Clock::time_point now = Clock::now();
  const Clock::duration lost = pacer->Begin(k, now);
  if (lost == Clock::duration::zero()) return now;
  // The agents could not answer while the plant was stopped: their answers are as old as they
  // were when it stopped, not older (the stall is the plant's, not a torque timeout).
  {
    std::lock_guard lock(mailbox.mutex);
    for (Clock::time_point& at : mailbox.latest_at) at += lost;
  }
  char detail[200];
  std::snprintf(detail, sizeof detail,
                "woke %.3f s late at tick %llu: resumed from now (%.3f s of wall time lost, not "
                "simulated); stall threshold %.3f s",
                Seconds(lost), static_cast<unsigned long long>(k), Seconds(lost),
                Seconds(pacer->config().stall_threshold));
  Event(stamp_ns, EventKind::kPlantStall, 0, detail);
  if (!config.quiet) std::fprintf(stderr, "convoy-plant: stalled: %s\n", detail);
  return now;
}

void PlantApp::Impl::PublishRealtimePoses(std::uint64_t k, std::int64_t stamp_ns) {
  MeasureAndPublish(k, stamp_ns);
  WritePoses();
  edge->ForwardAnswers(Clock::now(), false);  // while the agents compute
}

void PlantApp::Impl::RealtimeTick(std::uint64_t k, double t_s, std::int64_t stamp_ns,
                                  Clock::time_point now) {
  {
    std::lock_guard lock(mailbox.mutex);
    for (std::size_t i = 0; i < n; ++i) {
      answered[i] = mailbox.has_latest[i];
      if (answered[i]) {
        answers[i] = mailbox.latest[i];
        answer_at[i] = mailbox.latest_at[i];
      }
      out[i] = mailbox.scheduler.out(i) ? 1 : 0;
    }
  }
  ApplyActive();
  realtime_misses.BeginTick();
  for (std::size_t i = 0; i < n; ++i) {
    const bool late = !answered[i] || answers[i].tick < k;  // not the answer to pose k
    realtime_misses.Count(i, out[i] == 0 && late);
    const bool timed_out =
        TorqueTimedOut(i, answered[i] && now - answer_at[i] > torque_timeout, t_s, stamp_ns);
    tau[i] = !answered[i] ? Vec3::Zero()
             : timed_out  ? StoppingTorque(i)
                          : WithinTorqueLimit(i, answers[i].tau_nm);
    psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
    if (answered[i]) Account(i, t_s, answers[i]);
  }
  MirrorRos2(k, stamp_ns);
  ApplyBoardTorques(now);
  world->Step(tau, psi, scenario.step_s);
  SendBoardFeedback(Clock::now());
  MissEvents(k, stamp_ns);
}

bool PlantApp::Impl::TorqueTimedOut(std::size_t i, bool timed_out, double t_s,
                                    std::int64_t stamp_ns) {
  timed_out = timed_out && !(boards && boards->Drives(i));  // ApplyBoardTorques: its own
  if (timed_out && !unpowered[i]) {
    unpowered[i] = 1;
    unpowered_from_s[i] = t_s;
    ++torque_timeouts;
    if (!config.quiet) {
      std::fprintf(stderr,
                   "convoy-plant: robot %d: no torques for %.0f ms%s at t = %.2f s: its board "
                   "brakes the wheels until answers resume\n",
                   scenario.robots[i].id, scenario.plant.torque_timeout_ms,
                   realtime ? "" : " of sim time", t_s);
    }
  } else if (!timed_out && unpowered[i]) {
    unpowered[i] = 0;
    char detail[160];
    std::snprintf(detail, sizeof detail,
                  "no torques for %.0f ms: wheels braked from t = %.2f s until answers "
                  "resumed at t = %.2f s",
                  scenario.plant.torque_timeout_ms, unpowered_from_s[i], t_s);
    Event(stamp_ns, EventKind::kTorqueTimeout, scenario.robots[i].id, detail);
  }
  return timed_out;
}

Vec3 PlantApp::Impl::StoppingTorque(std::size_t i) const {
  // A timed-out board brakes its wheels at up to full torque (control::StoppingTorque, Eq. 2):
  // a robot cut off from its agent stops within a fraction of a second instead of driving on
  // a held torque, or coasting on its friction for seconds.
  return control::StoppingTorque(scenario.robots[i].model, world->state(i).q[2],
                                 world->state(i).q_dot, scenario.step_s);
}

void PlantApp::Impl::EndTorqueTimeouts(std::int64_t stamp_ns) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!unpowered[i]) continue;
    unpowered[i] = 0;
    char detail[160];
    std::snprintf(detail, sizeof detail,
                  "no torques for %.0f ms: wheels braked from t = %.2f s until the end of the "
                  "run",
                  scenario.plant.torque_timeout_ms, unpowered_from_s[i]);
    Event(stamp_ns, EventKind::kTorqueTimeout, scenario.robots[i].id, detail);
  }
}

}  // namespace convoy::plant_app
