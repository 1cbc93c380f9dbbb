// The robot model of Eq. 1-2: B = J^T by power balance, M from the kinetic energy, det B != 0,
// torque saturation and parameter validation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "convoy/control/formation.hpp"
#include "convoy/control/omni_model.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using testing::kSeed;
using testing::Uniform;
using testing::UniformVec3;

// Paper's parameters with every physical constant perturbed by up to +-50 %, so that a formula
// that only happens to match the defaults (e.g. a factor 2 on I_w D^2 / r^2) is caught.
// delta stays pi/6: the model of Eq. 1 (constant, diagonal M) assumes wheels 120 deg apart.
OmniParams RandomRobot(std::mt19937& rng) {
  OmniParams p;
  p.mass_kg *= Uniform(rng, 0.5, 1.5);
  p.wheel_radius_m *= Uniform(rng, 0.5, 1.5);
  p.center_to_wheel_m *= Uniform(rng, 0.5, 1.5);
  p.wheel_inertia_kgm2 *= Uniform(rng, 0.5, 1.5);
  p.body_inertia_kgm2 *= Uniform(rng, 0.5, 1.5);
  return p;
}

// B(theta) as printed in Section 2 of the paper (Eq. 2), written out independently.
Mat3 PaperInputMatrix(const OmniParams& p, double theta) {
  const double delta = p.wheel_offset_rad, d = p.center_to_wheel_m;
  Mat3 b;
  b << -std::sin(delta + theta), -std::sin(delta - theta), std::cos(theta),  //
      std::cos(delta + theta), -std::cos(delta - theta), std::sin(theta),    //
      d, d, d;
  return b / p.wheel_radius_m;
}

TEST(OmniModel, InputMatrixIsJacobianTransposeByPowerBalance) {
  // Wheel power tau . omega (omega = J q') must equal generalised power (B tau) . q'.
  std::mt19937 rng(kSeed);
  const OmniParams robot;
  for (int trial = 0; trial < 1000; ++trial) {
    const double theta = Uniform(rng, -10.0, 10.0);
    const Vec3 tau = UniformVec3(rng, -2.0, 2.0);
    const Vec3 qd = UniformVec3(rng, -3.0, 3.0);
    const double wheel_power = tau.dot(WheelJacobian(robot, theta) * qd);
    const double body_power = (InputMatrix(robot, theta) * tau).dot(qd);
    const double scale = tau.norm() * WheelJacobian(robot, theta).norm() * qd.norm();
    ASSERT_NEAR(wheel_power, body_power, 1e-12 * scale) << "theta=" << theta;
  }
}

TEST(OmniModel, InputMatrixMatchesPaperExpression) {
  std::mt19937 rng(kSeed + 1);
  const OmniParams robot;
  for (int trial = 0; trial < 200; ++trial) {
    const double theta = Uniform(rng, -10.0, 10.0);
    const Mat3 difference = InputMatrix(robot, theta) - PaperInputMatrix(robot, theta);
    ASSERT_LT(difference.norm(), 1e-12 * PaperInputMatrix(robot, theta).norm())
        << "theta=" << theta;
  }
}

// T(q') = 1/2 m (x'^2 + y'^2) + 1/2 I_0 theta'^2 + 1/2 I_w sum_i (J q')_i^2.
double KineticEnergy(const OmniParams& p, double theta, const Vec3& qd) {
  const Vec3 omega = WheelJacobian(p, theta) * qd;
  return 0.5 * p.mass_kg * (qd[0] * qd[0] + qd[1] * qd[1]) +
         0.5 * p.body_inertia_kgm2 * qd[2] * qd[2] +
         0.5 * p.wheel_inertia_kgm2 * omega.squaredNorm();
}

// Hessian of T with respect to q' by central finite differences (exact for a quadratic, up to
// rounding).
Mat3 KineticEnergyHessian(const OmniParams& p, double theta, const Vec3& qd, double h) {
  Mat3 hessian;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Vec3 ei = Vec3::Unit(i) * h, ej = Vec3::Unit(j) * h;
      hessian(i, j) =
          (KineticEnergy(p, theta, qd + ei + ej) - KineticEnergy(p, theta, qd + ei - ej) -
           KineticEnergy(p, theta, qd - ei + ej) + KineticEnergy(p, theta, qd - ei - ej)) /
          (4.0 * h * h);
    }
  }
  return hessian;
}

TEST(OmniModel, MassMatrixIsHessianOfKineticEnergyAndIndependentOfTheta) {
  std::mt19937 rng(kSeed + 2);
  for (int robot_trial = 0; robot_trial < 20; ++robot_trial) {
    const OmniParams robot = robot_trial == 0 ? OmniParams{} : RandomRobot(rng);
    const Mat3 mass = MassMatrix(robot);
    const double tolerance = 1e-7 * mass.norm();
    for (int trial = 0; trial < 20; ++trial) {
      const double theta = Uniform(rng, -10.0, 10.0);
      const Vec3 qd = UniformVec3(rng, -2.0, 2.0);
      const Mat3 hessian = KineticEnergyHessian(robot, theta, qd, 1e-2);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          ASSERT_NEAR(hessian(i, j), mass(i, j), tolerance)
              << "entry (" << i << "," << j << ") theta=" << theta << "\nhessian\n"
              << hessian << "\nM\n"
              << mass;
        }
      }
    }
  }
  // The paper's text can be read as I_0 + 3 I_w D^2 / (2 r^2); the energy says 3 I_w D^2 / r^2.
  const OmniParams paper;
  const double r2 = paper.wheel_radius_m * paper.wheel_radius_m;
  EXPECT_NEAR(MassDiagonal(paper)[2],
              paper.body_inertia_kgm2 + 3.0 * paper.wheel_inertia_kgm2 * paper.center_to_wheel_m *
                                            paper.center_to_wheel_m / r2,
              1e-15);
  EXPECT_NEAR(MassDiagonal(paper)[0], paper.mass_kg + 1.5 * paper.wheel_inertia_kgm2 / r2, 1e-15);
}

TEST(OmniModel, InputMatrixIsInvertibleForEveryHeading) {
  // With wheels 120 deg apart det B = 3 sqrt(3) D / (2 r^3) for every theta.
  std::mt19937 rng(kSeed + 3);
  const OmniParams robot;
  const double r = robot.wheel_radius_m;
  const double expected = 3.0 * std::sqrt(3.0) * robot.center_to_wheel_m / (2.0 * r * r * r);
  for (int trial = 0; trial < 1000; ++trial) {
    const double theta = Uniform(rng, -10.0, 10.0);
    const double det = InputMatrix(robot, theta).determinant();
    ASSERT_NEAR(std::abs(det), expected, 1e-9 * expected) << "theta=" << theta;
    ASSERT_GT(std::abs(det), 0.0);
  }
}

TEST(OmniModel, AccelerationIsEquationTwo) {
  std::mt19937 rng(kSeed + 4);
  const OmniParams robot;
  for (int trial = 0; trial < 100; ++trial) {
    const double theta = Uniform(rng, -4.0, 4.0);
    const Vec3 tau = UniformVec3(rng, -1.4, 1.4);
    const Vec3 psi = UniformVec3(rng, -5.0, 5.0);
    // M q'' = B tau + M psi (psi is an acceleration).
    const Vec3 qdd = Acceleration(robot, theta, tau, psi);
    const Vec3 residual = MassMatrix(robot) * (qdd - psi) - InputMatrix(robot, theta) * tau;
    ASSERT_LT(residual.norm(), 1e-12 * (1.0 + (InputMatrix(robot, theta) * tau).norm()));
  }
}

TEST(SaturateTorques, ClampsEachWheelAndReportsIt) {
  Vec3 inside(0.5, -1.0, 1.4);
  EXPECT_FALSE(SaturateTorques(inside, 1.4));
  EXPECT_EQ(inside, Vec3(0.5, -1.0, 1.4));  // exactly at the limit is not clamped

  Vec3 above(2.0, -0.3, 0.0);
  EXPECT_TRUE(SaturateTorques(above, 1.4));
  EXPECT_EQ(above, Vec3(1.4, -0.3, 0.0));

  Vec3 below(0.1, -7.0, -1.41);
  EXPECT_TRUE(SaturateTorques(below, 1.4));
  EXPECT_EQ(below, Vec3(0.1, -1.4, -1.4));

  Vec3 huge(1e300, -1e300, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(SaturateTorques(huge, 1.4));
  EXPECT_EQ(huge, Vec3(1.4, -1.4, 1.4));
}

// Runs Validate() on the default parameters with one field replaced.
template <class Field>
void ExpectRejected(Field OmniParams::*field, double value, const std::string& name) {
  OmniParams p;
  p.*field = value;
  try {
    p.Validate();
    ADD_FAILURE() << name << " = " << value << " was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_THAT(error.what(), ::testing::HasSubstr(name)) << "value " << value;
    EXPECT_THAT(error.what(), ::testing::HasSubstr("expected")) << "value " << value;
  }
}

TEST(OmniParams, ValidateAcceptsThePaperRobot) { EXPECT_NO_THROW(OmniParams{}.Validate()); }

TEST(OmniParams, ValidateRejectsNonPhysicalValuesNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const struct {
    double OmniParams::*field;
    const char* name;
  } fields[] = {
      {&OmniParams::mass_kg, "mass_kg"},
      {&OmniParams::wheel_radius_m, "wheel_radius_m"},
      {&OmniParams::center_to_wheel_m, "center_to_wheel_m"},
      {&OmniParams::wheel_inertia_kgm2, "wheel_inertia_kgm2"},
      {&OmniParams::body_inertia_kgm2, "body_inertia_kgm2"},
      {&OmniParams::torque_limit_nm, "torque_limit_nm"},
      {&OmniParams::wheel_offset_rad, "wheel_offset_rad"},
  };
  for (const auto& f : fields) {
    for (double bad : {0.0, -1.0, -1e-9, nan, inf, -inf}) ExpectRejected(f.field, bad, f.name);
  }
  // Wheels at delta, pi - delta, 3 pi / 2 coincide at delta = pi / 2; any delta other than pi / 6
  // makes M depend on theta (not diagonal), which the model of Eq. 1 does not describe.
  for (double bad : {kPi / 2, 1.0, kPi / 6 + 1e-6}) {
    ExpectRejected(&OmniParams::wheel_offset_rad, bad, "wheel_offset_rad");
  }
}

}  // namespace
}  // namespace convoy::control

namespace convoy::control {
namespace {

// The closed forms used by the controllers (no general inverse in a step) equal the inverses.
TEST(ClosedFormInverses, InputMatrixAndFollowerCouplingInverses) {
  const OmniParams p;
  for (double theta : {-3.0, -1.2, 0.0, 0.4, 2.9, 7.5}) {
    const Mat3 reference = InputMatrix(p, theta).inverse();
    EXPECT_LT((InputMatrixInverse(p, theta) - reference).norm(), 1e-12 * reference.norm())
        << "theta " << theta;
    EXPECT_LT((InputMatrixInverse(p, theta) * InputMatrix(p, theta) - Mat3::Identity()).norm(),
              1e-12);
  }
  for (const Vec3& eta : {Vec3(0.4, kPi / 4, 0.0), Vec3(0.05, -2.0, 1.0), Vec3(3.0, 3.1, -2.5)}) {
    const Mat3 product = FollowerCouplingInverse(eta) * FollowerCoupling(eta);
    EXPECT_LT((product - Mat3::Identity()).norm(), 1e-12) << eta.transpose();
  }
}

// A board braking at full torque: a slow robot is at rest after one Euler step of Eq. 2 with the
// stopping torque; a fast one is decelerated at the saturation, along -q_dot in every axis.
TEST(StoppingTorque, StopsASlowRobotInOneStepAndSaturatesForAFastOne) {
  std::mt19937 rng(kSeed);
  constexpr double kDt = 0.01;
  for (int trial = 0; trial < 200; ++trial) {
    const OmniParams p = RandomRobot(rng);
    const double theta = Uniform(rng, -kPi, kPi);
    const Vec3 slow = UniformVec3(rng, -1e-3, 1e-3);
    const Vec3 tau = StoppingTorque(p, theta, slow, kDt);
    EXPECT_LE(tau.cwiseAbs().maxCoeff(), p.torque_limit_nm + 1e-12);
    const Vec3 after = slow + kDt * Acceleration(p, theta, tau, Vec3::Zero());
    EXPECT_LT(after.norm(), 1e-12 + 1e-9 * slow.norm()) << "trial " << trial;
    const Vec3 fast = UniformVec3(rng, -3.0, 3.0);
    const Vec3 braking = StoppingTorque(p, theta, fast, kDt);
    const Vec3 unlimited = InputMatrixInverse(p, theta) * MassDiagonal(p).cwiseProduct(-fast / kDt);
    if (unlimited.cwiseAbs().maxCoeff() > p.torque_limit_nm) {
      EXPECT_NEAR(braking.cwiseAbs().maxCoeff(), p.torque_limit_nm, 1e-12) << "saturated";
    } else {
      EXPECT_LT((fast + kDt * Acceleration(p, theta, braking, Vec3::Zero())).norm(), 1e-9);
    }
    const Vec3 slower = fast + kDt * Acceleration(p, theta, braking, Vec3::Zero());
    const Vec3 sqrt_m = MassDiagonal(p).cwiseSqrt();
    EXPECT_LT(slower.cwiseProduct(sqrt_m).norm(), fast.cwiseProduct(sqrt_m).norm())
        << "the kinetic energy falls";
  }
}

}  // namespace
}  // namespace convoy::control
