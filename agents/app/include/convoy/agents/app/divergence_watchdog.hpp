#pragma once
// The divergence watchdog of one agent: notices a control loop that cannot hold, before the
// robot drives off. Fed one normal control step at a time (not the brake's), it trips when
//   - the error stays past its bound: a follower's |e_d| (Eq. 16, the distance axis of e_eta)
//     or a leader's position error |(e_x, e_y)| (Eq. 9) above max_error_m for longer than
//     max_error_duration_s, or above hard_error_m at all, or NaN. The duration lets a start
//     transient or a restart from far off (a follower braked for a lost leader that drove on)
//     come in: measured, the tail of a clean convoy-32 on the Bullet plant runs |e_d| up to
//     9.4 m and stays above 1 m for 5.0 s during its first turn, then converges to 0.3 mm; or
//   - the wheels stayed saturated on more than max_saturated_fraction of the last
//     saturation_window_s of steps (a full window, and at least saturation_arm_s after a
//     (re)start) while |z_hat| (the GPIO's total disturbance estimate, Eq. 12 / 19) grew by
//     more than min_z_hat_growth over that window: the observer explains the unmet demand as
//     an ever larger disturbance; or
//   - a loop that settled (|error| below settled_error_m for settled_duration_s) lets the error
//     stay above settled_max_error_m for longer than settled_max_error_duration_s.
// Once tripped it stays tripped (latched) until Reset(); AgentLoop resets it when its controller
// restarts (a new role or leader) and, once tripped, when a new assignment epoch comes; a new
// epoch with the same loop (the chain ahead changed) restarts the saturation test only. No
// allocation and no throw per step (the window is allocated at construction).
#include <cstdint>
#include <string>
#include <vector>

#include "convoy/control/types.hpp"
#include "convoy/domain/enums.hpp"

namespace convoy::agents {

struct DivergenceConfig {
  bool enabled = true;
  double max_error_m = 1.0;            // |e_d| (follower) or |(e_x, e_y)| (leader) bound ...
  double max_error_duration_s = 10.0;  // ... for longer than this
  double hard_error_m = 20.0;          // at once past this (>= max_error_m)
  // Both error bounds trip only on an error that GREW: more than this above the smallest error
  // since the last (re)start. A follower that resumes far from its leader (paused 3 s under the
  // paper's psi while the lockstep plant went on without it: 71 m) and closes in is not
  // diverging.
  double min_error_growth_m = 0.5;
  // A loop that has HELD loses that allowance: once |error| stayed below settled_error_m for
  // settled_duration_s since the last (re)start, an error above settled_max_error_m for longer
  // than settled_max_error_duration_s trips it (no growth needed). Under 30 % loss a settled
  // follower of convoy-10 swung past 1 m for up to 5.8 s at a time, never 10 s in a row, and
  // nothing reported it; its start transient (above) never settled first.
  // Off by default: it also trips healthy followers behind a re-inserted robot. In a
  // convoy-10-loss launch robot 5 rejoined metres from its slot after 26 s out, and robots
  // 8-10 swung 5.8-10.9 m off for over 2 s on the way back: the run exited 1. The loss rows it
  // was made for now hold without it (the real-time plant's re-sends: 30 % loss at every host
  // 0.21 mm; in process, 30 % loss without re-sends stays within its 1 m bound).
  bool settled_enabled = false;
  double settled_error_m = 0.05;
  double settled_duration_s = 2.0;
  double settled_max_error_m = 0.25;
  double settled_max_error_duration_s = 2.0;
  // The wheels must STAY saturated: over the network a re-chain (a follower handed a leader
  // 0.8 m further on) saturates the tail of the chain on about half of its steps for a second
  // or two while |z_hat| grows 2 -> 60 (up to 236 for the rejoining robot), and converges
  // (measured: distributed-10-partition with a 1 s window, a 50 % bound and a growth of 10
  // tripped 5-6 of 10 healthy robots in each of 5 runs).
  double saturation_window_s = 3.0;     // the window of steps the saturation test looks at
  double max_saturated_fraction = 0.9;  // in (0, 1]: more saturated steps than this ...
  double min_z_hat_growth = 50.0;       // ... while |z_hat| grew by more than this (> 0)
  // The saturation test is armed this long after the loop (re)started: a start from rest, or
  // a restart after safe stop, saturates the wheels and swings z_hat while the observer and
  // the chain converge. Measured on clean runs: convoy-32's tail saturates on 93-100 % of its
  // steps around t = 2 s with |z_hat| growing 35 -> 145, and converges by t = 8 s; under 30 %
  // torque loss convoy-10's |z_hat| goes 0 -> 110 in the first second and converges. Both
  // overlap what a real divergence looks like, so only time tells them apart. The error bound
  // (above) is always armed.
  double saturation_arm_s = 10.0;

  // Throws std::invalid_argument ("expected X, got Y"); step_s: the control step.
  void Validate(double step_s) const;
};

struct DivergenceTrip {
  enum class Cause { kNone, kError, kSaturation };
  Cause cause = Cause::kNone;
  double value = 0.0;  // kError: |error| (m); kSaturation: the saturated fraction
  double bound = 0.0;  // the bound it passed
  double z_hat_from = 0.0, z_hat_to = 0.0;  // kSaturation: |z_hat| a window ago and now
};
const char* ToString(DivergenceTrip::Cause cause);
// For logs and the run event: "error 1.234 m past its bound 1.000 m", "wheels saturated on
// 93 % of the window (bound 50 %) while |z_hat| grew 35 -> 145". Allocates: not per tick.
std::string Describe(const DivergenceTrip& trip);

class DivergenceWatchdog {
 public:
  // config must be valid for step_s (Validate()).
  DivergenceWatchdog(const DivergenceConfig& config, double step_s);

  // One normal control step of `role` (kOut: ignored). Returns true on the step that trips it.
  bool Update(domain::Role role, const control::Vec3& error, const control::Vec3& z_hat,
              bool saturated);
  void Reset();
  // The saturation test alone starts over (its window empty, armed saturation_arm_s from now);
  // the error bounds keep their history. For a loop that goes on while the chain ahead of it
  // changes (a new assignment epoch with the same leader).
  void RestartSaturationTest();

  bool tripped() const { return trip_.cause != DivergenceTrip::Cause::kNone; }
  const DivergenceTrip& trip() const { return trip_; }
  // Of the steps in the window so far (0 when empty).
  double saturated_fraction() const;

 private:
  struct Sample {
    bool saturated = false;
    double z_hat_norm = 0.0;
  };
  DivergenceConfig config_;
  std::vector<Sample> window_;  // ring buffer, sized once
  std::size_t head_ = 0, count_ = 0, saturated_count_ = 0;
  std::size_t arm_steps_ = 0;  // saturation_arm_s in steps
  std::size_t steps_since_reset_ = 0;
  std::size_t error_steps_ = 0;          // max_error_duration_s in steps
  std::size_t steps_over_ = 0;           // consecutive steps past max_error_m
  std::size_t settled_steps_ = 0;        // settled_duration_s in steps
  std::size_t settled_error_steps_ = 0;  // settled_max_error_duration_s in steps
  std::size_t steps_below_settled_ = 0;  // consecutive steps below settled_error_m
  std::size_t steps_over_settled_ = 0;   // consecutive steps past settled_max_error_m
  bool settled_ = false;                 // held once since the last reset
  double min_error_m_ = 0.0;             // the smallest error since the last reset
  bool has_min_error_ = false;
  DivergenceTrip trip_;
};

}  // namespace convoy::agents
