#pragma once
// The plant: the true physics of N three-wheeled omnidirectional robots (Ramirez-Neria et al.
// 2023, Eq. 1-2), no DDS, no clock. Two interchangeable implementations of one interface:
//
//   ModelPlant   - Eq. 2 itself, integrated with RK4 (the nominal model, a reference).
//   BulletPlant  - a Bullet rigid-body world: collisions between robots and with obstacles,
//                  friction, inclined platforms (the paper's Section 5.2 experiments).
//
// and a pose sensor (seeded noise, latency in whole ticks) standing for the motion capture.
// Parameters are const structs given at construction; Step() mutates the state only, never
// allocates and never throws (broken invariants, e.g. wrong span sizes, abort with a message).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "convoy/control/omni_model.hpp"
#include "convoy/control/types.hpp"

namespace convoy::physics {

// A config struct's field outside its limits, thrown by the configs' Validate(). what() reads
// "<Config>.<field>: expected X, got Y". field() ("tilt_rad", "platforms[2].tilt_rad") and
// problem() ("expected X, got Y") let a loader report the error where the value was written.
class ConfigError : public std::invalid_argument {
 public:
  ConfigError(const std::string& config, std::string field, std::string problem)
      : std::invalid_argument(config + "." + field + ": " + problem),
        field_(std::move(field)),
        problem_(std::move(problem)) {}

  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string field_;
  std::string problem_;
};

// State of one robot in the world frame: q = (x_m, y_m, theta_rad), q_dot its time derivative.
// theta is continuous (unwrapped): it does not jump by 2 pi when the robot turns.
struct RobotState {
  control::Vec3 q = control::Vec3::Zero();
  control::Vec3 q_dot = control::Vec3::Zero();
};

// The common interface of both plants: N robots, stepped with wheel torques held over dt_s, plus
// an external disturbance acceleration psi per robot (the paper's psi, Eq. 2: M q'' = B tau +
// M psi). Robots are indexed 0..size()-1 in the order given at construction.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual std::size_t size() const = 0;
  virtual const RobotState& state(std::size_t index) const = 0;
  // Advances by dt_s > 0 with tau_nm[i] (wheel torques) and psi[i] held. Both spans have size()
  // entries. A non-finite torque or psi entry is replaced by zero and counted (see
  // nonfinite_input_count). No allocation.
  virtual void Step(std::span<const control::Vec3> tau_nm, std::span<const control::Vec3> psi,
                    double dt_s) = 0;
  // An inactive robot (out of the convoy) is braked whatever Step is given: at the start of each
  // step its wheels get the torque that would stop it within the step (control::StoppingTorque,
  // saturated), as its motor board would; it stays a body (psi, friction, slopes and contacts
  // still act on it, so under psi it creeps at about |psi| dt). All robots start active.
  virtual void SetActive(std::size_t index, bool active) = 0;
  virtual bool active(std::size_t index) const = 0;
  // Number of non-finite torque/psi entries replaced by zero since construction.
  virtual std::uint64_t nonfinite_input_count() const = 0;
  // Simulated time since construction, the sum of the dt_s given to Step.
  virtual double time_s() const = 0;
};

// What both plants keep alike: the robots' parameters (validated) and states (finite at the
// start), which robots are active, the count of non-finite inputs and the sim time. A plant
// implements Step on top, taking each robot's inputs through HeldInputs.
class PlantBase : public Plant {
 public:
  std::size_t size() const final { return states_.size(); }
  const RobotState& state(std::size_t index) const final;
  void SetActive(std::size_t index, bool active) final;
  bool active(std::size_t index) const final;
  std::uint64_t nonfinite_input_count() const final { return nonfinite_inputs_; }
  double time_s() const final { return time_s_; }

 protected:
  // Throws std::invalid_argument ("expected X, got Y") on invalid parameters, a size mismatch
  // between robots and initial (named after `plant_name`) or a non-finite initial state.
  PlantBase(const char* plant_name, std::vector<control::OmniParams> robots,
            std::vector<RobotState> initial);

  // Robot i's inputs as Step applies them over dt_s (Plant::Step): the braking torque when
  // inactive, non-finite entries replaced by zero and counted. No allocation.
  void HeldInputs(std::size_t i, const control::Vec3& tau_nm, const control::Vec3& psi, double dt_s,
                  control::Vec3& tau_held, control::Vec3& psi_held);

  std::vector<control::OmniParams> robots_;
  std::vector<RobotState> states_;
  std::vector<char> active_;
  std::uint64_t nonfinite_inputs_ = 0;
  double time_s_ = 0.0;
};

// Substeps per Step of either plant: 1 to kMaxSubsteps (a typo such as 1e7 would stall every
// Step for seconds).
inline constexpr int kMaxSubsteps = 100000;

// Eq. 2, q'' = M^-1 B(theta) tau + psi, integrated with classical RK4 at `substeps` fixed steps
// of dt_s / substeps per Step, torques and psi held (zero-order hold). No friction, no contacts.
class ModelPlant final : public PlantBase {
 public:
  // Throws std::invalid_argument ("expected X, got Y") on invalid parameters, a size mismatch
  // between robots and initial, a non-finite initial state or substeps outside 1..kMaxSubsteps.
  ModelPlant(std::vector<control::OmniParams> robots, std::vector<RobotState> initial,
             int substeps);

  void Step(std::span<const control::Vec3> tau_nm, std::span<const control::Vec3> psi,
            double dt_s) override;

 private:
  int substeps_;
};

// Configuration of the Bullet world: a plain aggregate, validated once by Validate() (the
// scenario loader calls it, BulletPlant's constructor too). substeps is ModelPlant's as well.
struct BulletConfig {
  double gravity_mps2 = 9.81;  // only acts through platforms (see Platform)
  // Ground contact friction, translational (isotropic in the plane) and about z. Viscous:
  // F = -c v. Coulomb: F = -mu v/|v| while sliding; at (near) rest it holds the robot as long as
  // the other forces stay below mu (stick), so there is no chatter and no smoothing parameter.
  double viscous_friction_n_s_per_m = 0.0, coulomb_friction_n = 0.0;
  double angular_viscous_friction_nm_s_per_rad = 0.0, angular_coulomb_friction_nm = 0.0;
  int substeps = 10;  // fixed steps of dt_s / substeps per Step (forces re-evaluated)
  // A rectangular inclined region of the ground, seen from above. The plant stays planar: while a
  // robot's centre (x, y) is inside [x_min_m, x_max_m] x [y_min_m, y_max_m] it feels the slope's
  // gravity component m g sin(tilt_rad) downhill (m: the robot's mass_kg). The slope rises by
  // tilt_rad in the direction uphill_heading_rad (0: rising along +x, so the pull is along -x);
  // a negative tilt falls along that direction. Where platforms overlap, the first one listed
  // wins. Unmodelled by the controller: it is the disturbance of the paper's experiment 2.
  struct Platform {
    // |tilt_rad| < pi/4 (45 deg). Planar, the plant leaves out what else a slope does: the
    // wheels push along the surface (plan-view motion shorter by cos(tilt)), the normal force
    // and with it the traction drop by cos(tilt), and a wheel holds on the slope only while
    // tan(tilt) stays below its friction coefficient, which is rarely above 1. At the paper's
    // 10 deg these are small (cos = 0.985, tan = 0.18); up to 45 deg (tan = 1) the plant is a
    // rough picture of a robot that could stay on the slope; steeper, it would simulate a climb
    // no wheeled robot makes. (pi/2, a wall, is merely where the pull formula breaks down.)
    static constexpr double kMaxAbsTiltRad = 0.25 * control::kPi;

    double x_min_m = 0.0, x_max_m = 0.0, y_min_m = 0.0, y_max_m = 0.0;
    double tilt_rad = 0.0;            // |tilt_rad| < kMaxAbsTiltRad
    double uphill_heading_rad = 0.0;  // world-frame direction in which the slope rises

    void Validate() const;  // throws ConfigError naming the field ("tilt_rad")
  };
  std::vector<Platform> platforms;
  // A static vertical cylinder the robots collide with.
  struct Obstacle {
    double x_m = 0.0, y_m = 0.0, radius_m = 0.0;  // radius_m > 0

    void Validate() const;  // throws ConfigError naming the field ("radius_m")
  };
  std::vector<Obstacle> obstacles;
  double robot_radius_m = 0.15, robot_height_m = 0.1;  // collision cylinder of each robot

  // Throws ConfigError naming the field: "substeps", "platforms[1].tilt_rad", ...
  void Validate() const;
};

// Bullet rigid-body world (Bullet 3, double precision). Each robot is a btCylinderShapeZ body
// whose mass is M11 = m + 3 I_w / (2 r^2) and whose z inertia is M33 (Eq. 1, wheel inertia folded
// in), constrained to planar motion (linear factor (1, 1, 0), angular factor (0, 0, 1)); the
// ground is implicit in that constraint. Each of the config's substeps applies the generalised
// force B(theta) tau + M psi (Eq. 2) + slope gravity + friction to every robot, then steps Bullet
// once by the fixed step dt_s / substeps. The force is shaped so that Bullet's semi-implicit
// Euler becomes second order (see bullet_plant.cpp): on flat frictionless ground it follows
// ModelPlant to micrometres. Robots collide with each other and with obstacles.
// Deterministic: the same construction and inputs give bit-identical states.
class BulletPlant final : public PlantBase {
 public:
  // Throws std::invalid_argument on invalid parameters/config, a size mismatch, a non-finite
  // initial state or initial robots overlapping each other or an obstacle.
  BulletPlant(std::vector<control::OmniParams> robots, std::vector<RobotState> initial,
              BulletConfig config);
  ~BulletPlant() override;
  BulletPlant(const BulletPlant&) = delete;
  BulletPlant& operator=(const BulletPlant&) = delete;

  void Step(std::span<const control::Vec3> tau_nm, std::span<const control::Vec3> psi,
            double dt_s) override;

  const BulletConfig& config() const { return config_; }

 private:
  struct World;  // Bullet objects; keeps Bullet's headers out of this one

  void ReadBack(std::size_t index, double substep_s);

  std::vector<control::Vec3> mass_diagonal_;
  BulletConfig config_;
  std::vector<control::Vec3> tau_held_;  // sanitised inputs of the current Step
  std::vector<control::Vec3> psi_held_;
  std::vector<control::Vec3> last_accel_;     // q'' applied over the last internal step
  std::vector<control::Vec3> free_velocity_;  // Bullet's velocity after it, without contacts
  std::unique_ptr<World> world_;
};

// Pose sensor (motion capture): seeded Gaussian noise on x, y (same std) and theta, and a latency
// of a whole number of plant ticks.
// It measures once per plant tick: its rate is the plant's. A plain aggregate, validated once.
struct SensorConfig {
  double position_noise_stddev_m = 0.0, angle_noise_stddev_rad = 0.0;  // >= 0
  double latency_s = 0.0;  // >= 0, rounded to the nearest whole number of ticks of dt_s
  std::uint64_t seed = 1;

  void Validate() const;  // throws ConfigError naming the field ("latency_s")
};

class PoseSensor {
 public:
  // Ring buffers of latency_ticks() + 1 poses per robot are allocated here, once. Throws
  // std::invalid_argument on an invalid config, robots == 0 or dt_s not a finite value > 0.
  PoseSensor(SensorConfig config, std::size_t robots, double dt_s);

  // Call once per robot and per plant tick with the true state of that tick. Returns the pose of
  // latency_ticks() calls before (the oldest one recorded while fewer calls have been made) plus
  // noise. Deterministic for a seed; each robot has its own random stream, so the result does
  // not depend on the order in which robots are measured. No allocation.
  control::Vec3 Measure(std::size_t index, const RobotState& truth);

  std::size_t latency_ticks() const { return latency_ticks_; }
  std::size_t size() const { return channels_.size(); }

 private:
  struct Channel {
    std::uint64_t rng[4] = {};  // xoshiro256** state
    double spare = 0.0;         // second Box-Muller deviate
    bool has_spare = false;
    std::size_t head = 0;    // next slot to write
    std::size_t filled = 0;  // slots written so far (saturates at the ring size)
  };
  double Gaussian(Channel& channel);

  SensorConfig config_;
  std::size_t latency_ticks_;
  std::vector<Channel> channels_;
  std::vector<control::Vec3> ring_;  // robots x (latency_ticks_ + 1)
};

}  // namespace convoy::physics
