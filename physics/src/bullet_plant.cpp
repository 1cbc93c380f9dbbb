// BulletPlant: the robots of Eq. 1-2 (Ramirez-Neria et al. 2023) as planar Bullet rigid bodies.
//
// Why planar bodies and an implicit ground: the model is planar (q = x, y, theta), and the
// acceptance criterion is that Bullet follows it to 1 mm on flat ground. A robot body is
// therefore constrained to the plane (linear factor (1, 1, 0), angular factor (0, 0, 1)) and
// the ground's normal force is that constraint: there is no ground body and no ground contact
// (a frictionless contact would only cost solver time, a frictional one would fight the wheel
// model). What the ground does in the plane - friction and the pull of a slope - is applied as
// explicit forces, re-evaluated at every internal step. An inclined platform thus adds
// m g sin(tilt) downhill, the unmodelled disturbance of the paper's experiment 2, without
// tilting the body (the x-y coordinates stay those of the plan view; cos(10 deg) = 0.985).
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <btBulletDynamicsCommon.h>

#include "check.hpp"
#include "convoy/physics/plant.hpp"

namespace convoy::physics {
namespace {

using control::Vec3;

// Collision groups beyond Bullet's predefined filter bits.
constexpr int kRobotGroup = 1 << 6;
constexpr int kObstacleGroup = 1 << 7;
// Coulomb coefficient of body-body contacts (robot-robot and robot-obstacle), restitution 0.
constexpr double kContactFriction = 0.5;

// Ground friction over one internal step h, integrated implicitly. v_free is the velocity the
// step would end with without friction. Coulomb (-mu v / |v|) first, backward Euler with the
// subgradient at zero: if mu can stop the robot within the step it stops exactly (stick, no
// chatter around zero), else the speed drops by h mu / inertia. Viscous (-c v) then decays the
// result by exp(-h c / inertia), exact for free decay. Unconditionally stable for any c, mu, h.
// Returns the friction force (or torque) to apply over the step.
template <int N>
Eigen::Matrix<double, N, 1> GroundFriction(const Eigen::Matrix<double, N, 1>& v_free,
                                           double inertia, double h, double c, double mu) {
  const double speed = v_free.norm();
  const double coulomb_dv = h * mu / inertia;  // speed Coulomb friction removes in one step
  if (speed <= coulomb_dv) return (-inertia / h) * v_free;
  const Eigen::Matrix<double, N, 1> v_new =
      v_free * ((speed - coulomb_dv) / speed * std::exp(-h * c / inertia));
  return (inertia / h) * (v_new - v_free);
}

}  // namespace

// The Bullet objects. Declaration order is construction order; the destructor takes the bodies
// out of the world before anything is destroyed.
struct BulletPlant::World {
  btDefaultCollisionConfiguration collision_configuration;
  btCollisionDispatcher dispatcher{&collision_configuration};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld dynamics{&dispatcher, &broadphase, &solver, &collision_configuration};
  std::unique_ptr<btCylinderShapeZ> robot_shape;
  std::vector<std::unique_ptr<btCylinderShapeZ>> obstacle_shapes;
  std::vector<std::unique_ptr<btRigidBody>> robot_bodies;
  std::vector<std::unique_ptr<btRigidBody>> obstacle_bodies;

  ~World() {
    for (auto& body : robot_bodies) dynamics.removeRigidBody(body.get());
    for (auto& body : obstacle_bodies) dynamics.removeRigidBody(body.get());
  }
};

BulletPlant::BulletPlant(std::vector<control::OmniParams> robots, std::vector<RobotState> initial,
                         BulletConfig config)
    : PlantBase("BulletPlant", std::move(robots), std::move(initial)), config_(std::move(config)) {
  config_.Validate();
  const std::size_t n = robots_.size();
  // Overlapping bodies at the start would be pushed apart by the solver: reject them instead.
  const double radius = config_.robot_radius_m;
  for (std::size_t i = 0; i < n; ++i) {
    const auto xy = states_[i].q.head<2>();
    for (std::size_t j = i + 1; j < n; ++j) {
      const double distance = (states_[j].q.head<2>() - xy).norm();
      if (distance < 2.0 * radius) {
        internal::Reject("robot " + std::to_string(i) + " and robot " + std::to_string(j) +
                             " initial centre distance",
                         ">= 2 robot_radius_m", distance);
      }
    }
    for (std::size_t k = 0; k < config_.obstacles.size(); ++k) {
      const BulletConfig::Obstacle& o = config_.obstacles[k];
      const double distance = std::hypot(xy[0] - o.x_m, xy[1] - o.y_m);
      if (distance < radius + o.radius_m) {
        internal::Reject(
            "robot " + std::to_string(i) + " initial distance to obstacle " + std::to_string(k),
            ">= robot_radius_m + obstacle radius_m", distance);
      }
    }
  }

  mass_diagonal_.reserve(n);
  for (const control::OmniParams& p : robots_) mass_diagonal_.push_back(control::MassDiagonal(p));
  tau_held_.assign(n, Vec3::Zero());
  psi_held_.assign(n, Vec3::Zero());
  last_accel_.assign(n, Vec3::Zero());
  free_velocity_.assign(n, Vec3::Zero());

  world_ = std::make_unique<World>();
  btDiscreteDynamicsWorld& dynamics = world_->dynamics;
  dynamics.setGravity(btVector3(0, 0, 0));  // gravity acts through the platforms only
  // Deterministic without m_deterministicOverlappingPairs (which sorts a freshly allocated copy
  // of the pair array every step): the pair cache hashes the proxies' unique ids, which follow
  // the (fixed) order in which bodies are added; no body is added or removed after this.

  const double half_height = 0.5 * config_.robot_height_m;
  // Obstacles: static cylinders twice the robots' height, centred at the robots' centre height,
  // so that a contact is always between side surfaces.
  for (const BulletConfig::Obstacle& o : config_.obstacles) {
    auto shape =
        std::make_unique<btCylinderShapeZ>(btVector3(o.radius_m, o.radius_m, 2.0 * half_height));
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape.get());
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(btVector3(o.x_m, o.y_m, half_height));
    info.m_friction = kContactFriction;
    info.m_restitution = 0.0;
    auto body = std::make_unique<btRigidBody>(info);
    dynamics.addRigidBody(body.get(), kObstacleGroup, kRobotGroup);
    world_->obstacle_shapes.push_back(std::move(shape));
    world_->obstacle_bodies.push_back(std::move(body));
  }

  world_->robot_shape = std::make_unique<btCylinderShapeZ>(btVector3(radius, radius, half_height));
  world_->robot_bodies.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& m = mass_diagonal_[i];
    // Eq. 1: body mass M11 = m + 3 I_w / (2 r^2) and z inertia M33 (wheel inertia folded in).
    // The x and y inertias (a solid cylinder's) play no part: rotation is about z only.
    const double tilt_inertia =
        m[0] * (3.0 * radius * radius + config_.robot_height_m * config_.robot_height_m) / 12.0;
    btRigidBody::btRigidBodyConstructionInfo info(m[0], nullptr, world_->robot_shape.get(),
                                                  btVector3(tilt_inertia, tilt_inertia, m[2]));
    info.m_startWorldTransform.setIdentity();
    info.m_startWorldTransform.setOrigin(btVector3(states_[i].q[0], states_[i].q[1], half_height));
    info.m_startWorldTransform.setRotation(btQuaternion(btVector3(0, 0, 1), states_[i].q[2]));
    info.m_friction = kContactFriction;
    info.m_restitution = 0.0;
    info.m_linearDamping = 0.0;
    info.m_angularDamping = 0.0;
    auto body = std::make_unique<btRigidBody>(info);
    body->setLinearFactor(btVector3(1, 1, 0));
    body->setAngularFactor(btVector3(0, 0, 1));
    // No world gravity and no gyroscopic term (zero anyway for a spin about a principal axis,
    // but its implicit solve would add rounding noise).
    body->setFlags(BT_DISABLE_WORLD_GRAVITY);
    body->setActivationState(DISABLE_DEACTIVATION);  // a sleeping body would ignore our forces
    body->setLinearVelocity(btVector3(states_[i].q_dot[0], states_[i].q_dot[1], 0));
    body->setAngularVelocity(btVector3(0, 0, states_[i].q_dot[2]));
    dynamics.addRigidBody(body.get(), kRobotGroup, kRobotGroup | kObstacleGroup);
    world_->robot_bodies.push_back(std::move(body));
  }
}

BulletPlant::~BulletPlant() = default;

void BulletPlant::Step(std::span<const Vec3> tau_nm, std::span<const Vec3> psi, double dt_s) {
  const std::size_t n = states_.size();
  CONVOY_PLANT_CHECK(tau_nm.size() == n, "BulletPlant::Step");
  CONVOY_PLANT_CHECK(psi.size() == n, "BulletPlant::Step");
  CONVOY_PLANT_CHECK(std::isfinite(dt_s) && dt_s > 0.0, "BulletPlant::Step");
  for (std::size_t i = 0; i < n; ++i)
    HeldInputs(i, tau_nm[i], psi[i], dt_s, tau_held_[i], psi_held_[i]);

  const double h = dt_s / config_.substeps;
  const double c = config_.viscous_friction_n_s_per_m;
  const double mu = config_.coulomb_friction_n;
  const double c_angular = config_.angular_viscous_friction_nm_s_per_rad;
  const double mu_angular = config_.angular_coulomb_friction_nm;
  const bool translational_friction = c > 0.0 || mu > 0.0;
  const bool angular_friction = c_angular > 0.0 || mu_angular > 0.0;
  btDiscreteDynamicsWorld& dynamics = world_->dynamics;

  for (int s = 0; s < config_.substeps; ++s) {
    for (std::size_t i = 0; i < n; ++i) {
      btRigidBody& body = *world_->robot_bodies[i];
      const control::OmniParams& p = robots_[i];
      const Vec3& m = mass_diagonal_[i];
      const Vec3& q = states_[i].q;
      Vec3& a_last = last_accel_[i];
      // True velocity at the start of the step: the one ReadBack reported.
      const Vec3 v = states_[i].q_dot;
      // Eq. 2 times M: generalised force B(theta) tau + M psi (x, y force; torque about z),
      // B at the step's midpoint angle (second order in h while the robot turns).
      const double theta_mid = q[2] + 0.5 * h * v[2];
      Vec3 f = control::InputMatrix(p, theta_mid) * tau_held_[i] + m.cwiseProduct(psi_held_[i]);
      for (const BulletConfig::Platform& platform : config_.platforms) {
        if (q[0] >= platform.x_min_m && q[0] <= platform.x_max_m && q[1] >= platform.y_min_m &&
            q[1] <= platform.y_max_m) {
          // Slope gravity on the physical mass, pointing downhill.
          const double pull_n = p.mass_kg * config_.gravity_mps2 * std::sin(platform.tilt_rad);
          f[0] -= pull_n * std::cos(platform.uphill_heading_rad);
          f[1] -= pull_n * std::sin(platform.uphill_heading_rad);
          break;
        }
      }
      if (translational_friction) {
        const Eigen::Vector2d v_free(v[0] + h * f[0] / m[0], v[1] + h * f[1] / m[1]);
        f.head<2>() += GroundFriction<2>(v_free, m[0], h, c, mu);
      }
      if (angular_friction) {
        const Eigen::Matrix<double, 1, 1> w_free(v[2] + h * f[2] / m[2]);
        f[2] += GroundFriction<1>(w_free, m[2], h, c_angular, mu_angular)[0];
      }
      // Bullet's integrator is semi-implicit Euler (v_b += h F / M, then x += h v_b), which is
      // off by h/2 times the velocity change for a force held over the step. Applying the mean
      // of this step's and the last step's accelerations keeps Bullet's velocity at v - h a / 2
      // and makes the step exact for an acceleration held over it: x' = x + h v + h^2 a / 2,
      // v' = v + h a (velocity Verlet in effect). Contact impulses act on Bullet's velocity
      // as usual; ReadBack accounts for them.
      const Vec3 a = f.cwiseQuotient(m);
      const Vec3 applied = m.cwiseProduct(0.5 * (a + a_last));
      a_last = a;
      const btVector3& vb = body.getLinearVelocity();
      free_velocity_[i] =
          Vec3(vb.x(), vb.y(), body.getAngularVelocity().z()) + h * applied.cwiseQuotient(m);
      body.applyCentralForce(btVector3(applied[0], applied[1], 0));
      body.applyTorque(btVector3(0, 0, applied[2]));
    }
    // One fixed internal step of exactly h (local time h / h = 1 step, remainder 0): forces
    // are cleared afterwards and re-applied above with the new state.
    dynamics.stepSimulation(h, 1, h);
    for (std::size_t i = 0; i < n; ++i) ReadBack(i, h);
  }
  time_s_ += dt_s;
}

void BulletPlant::ReadBack(std::size_t index, double h) {
  const btRigidBody& body = *world_->robot_bodies[index];
  const btTransform& transform = body.getWorldTransform();
  const btMatrix3x3& basis = transform.getBasis();
  RobotState& state = states_[index];
  state.q[0] = transform.getOrigin().x();
  state.q[1] = transform.getOrigin().y();
  // Unwrap yaw: Bullet limits a step's rotation to pi/2, so the nearest 2 pi branch to the
  // previous theta is the right one.
  const double yaw = std::atan2(basis[1][0], basis[0][0]);
  state.q[2] += std::remainder(yaw - state.q[2], 2.0 * control::kPi);
  // Bullet's velocity lags the true one by half a kick of the step's acceleration: the applied
  // one plus that of the contacts, which Bullet's solver added to its velocity as a whole kick
  // (zero without contact, up to rounding). Without the contact term a robot pushed against
  // another would report a speed of h a / 2 while it stands still.
  const Vec3 bullet_velocity(body.getLinearVelocity().x(), body.getLinearVelocity().y(),
                             body.getAngularVelocity().z());
  const Vec3 contact_accel = (bullet_velocity - free_velocity_[index]) / h;
  state.q_dot = bullet_velocity + (0.5 * h) * (last_accel_[index] + contact_accel);
}

}  // namespace convoy::physics
