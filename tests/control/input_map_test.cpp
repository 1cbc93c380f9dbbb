// The controllers' input maps in closed form (input_map.hpp) against the straightforward matrix
// forms: M^-1 B(theta) and B^-1 M (Eq. 2, 9, 14), A_F M^-1 B(theta_F) and its numerical inverse
// (Eq. 7-8, 16, 21), over many random angles, distances and vectors; and the robot constants
// (OmniConstants) against the functions they are derived from.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "convoy/control/controller.hpp"
#include "convoy/control/formation.hpp"
#include "convoy/control/input_map.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using testing::kSeed;
using testing::Uniform;
using testing::UniformVec3;

// Column j of a linear map: the map applied to the unit vector e_j.
template <class Map>
Mat3 ForwardMatrix(const Map& map) {
  Mat3 m;
  for (int j = 0; j < 3; ++j) m.col(j) = map.Apply(Vec3::Unit(j));
  return m;
}
template <class Map>
Mat3 InverseMatrix(const Map& map) {
  Mat3 m;
  for (int j = 0; j < 3; ++j) m.col(j) = map.Inverse(Vec3::Unit(j));
  return m;
}

double RelativeError(const Mat3& got, const Mat3& want) {
  return (got - want).norm() / want.norm();
}

TEST(OmniConstants, AreTheModelFunctionsValues) {
  std::mt19937 rng(kSeed + 300);
  for (int k = 0; k < 20; ++k) {
    OmniParams p;
    p.mass_kg = Uniform(rng, 0.5, 5.0);
    p.wheel_radius_m = Uniform(rng, 0.01, 0.1);
    p.center_to_wheel_m = Uniform(rng, 0.05, 0.3);
    p.wheel_inertia_kgm2 = Uniform(rng, 1e-5, 1e-4);
    p.body_inertia_kgm2 = Uniform(rng, 1e-3, 1e-1);
    const OmniConstants c(p);
    EXPECT_EQ(c.params(), p);
    EXPECT_EQ(c.mass, MassDiagonal(p));
    EXPECT_EQ(c.sin_delta, std::sin(p.wheel_offset_rad));
    EXPECT_EQ(c.cos_delta, std::cos(p.wheel_offset_rad));
    // M^-1 B = diag(1/m) J^T: its entries are the wheels' sines and cosines times these.
    const Mat3 j = WheelJacobian(p, 0.0) * p.wheel_radius_m;  // rows (-s_i, c_i, D)
    const Mat3 g = MassDiagonal(p).cwiseInverse().asDiagonal() * InputMatrix(p, 0.0);
    EXPECT_NEAR(g(0, 0), j(0, 0) * c.accel_per_torque_xy, 1e-12 * std::abs(g(0, 0)));
    EXPECT_NEAR(g(2, 0), c.accel_per_torque_theta, 1e-12 * std::abs(g(2, 0)));
    const Mat3 h = InputMatrixInverse(p, 0.0) * MassMatrix(p);  // B^-1 M
    EXPECT_NEAR(h(0, 1), j(0, 1) * c.torque_per_accel_xy, 1e-12 * std::abs(h(0, 1)));
    EXPECT_NEAR(h(0, 2), c.torque_per_accel_theta, 1e-12 * std::abs(h(0, 2)));
  }
}

TEST(InputMap, LeaderIsMInverseBAndItsInverseBitwise) {
  const OmniParams robot;
  const OmniConstants constants(robot);
  std::mt19937 rng(kSeed + 301);
  for (int k = 0; k < 2000; ++k) {
    const double theta = Uniform(rng, -20.0, 20.0);
    const LeaderInputMap map(constants, std::sin(theta), std::cos(theta));
    const Vec3 tau = UniformVec3(rng, -2.0, 2.0);
    const Vec3 v = UniformVec3(rng, -50.0, 50.0);
    // The same arithmetic as the model's matrix forms: equal to the last bit.
    ASSERT_EQ(map.Apply(tau), Acceleration(robot, theta, tau, Vec3::Zero())) << theta;
    ASSERT_EQ(map.Inverse(v),
              Vec3(InputMatrixInverse(robot, theta) * MassDiagonal(robot).cwiseProduct(v)))
        << theta;
    // And G^-1 G = I.
    ASSERT_LT((map.Inverse(map.Apply(tau)) - tau).norm(), 1e-12 * tau.norm()) << theta;
  }
}

TEST(InputMap, FollowerIsAFMInverseBAndItsNumericalInverse) {
  std::mt19937 rng(kSeed + 302);
  double worst_forward = 0.0, worst_inverse = 0.0;
  for (int k = 0; k < 5000; ++k) {
    OmniParams robot;
    if (k % 2 == 1) {  // a different robot as well
      robot.mass_kg = Uniform(rng, 0.5, 5.0);
      robot.wheel_radius_m = Uniform(rng, 0.01, 0.1);
      robot.center_to_wheel_m = Uniform(rng, 0.05, 0.3);
    }
    const OmniConstants constants(robot);
    // Poses anywhere, headings over several turns, distances from 1 mm to 10 m.
    const Vec3 q_leader(Uniform(rng, -5, 5), Uniform(rng, -5, 5), Uniform(rng, -20, 20));
    const double d = std::pow(10.0, Uniform(rng, -3.0, 1.0));
    const double bearing = Uniform(rng, -kPi, kPi);
    const Vec3 q_follower = q_leader - Vec3(d * std::cos(bearing), d * std::sin(bearing), 0.0) +
                            Vec3(0.0, 0.0, Uniform(rng, -20, 20));
    const Vec3 eta = FormationCoordinates(q_leader, q_follower);
    // The direct formula: A_F M^-1 B(theta_F) as three matrices (Eq. 8), inverted by LU.
    const Mat3 g = FollowerInputMatrix(robot, eta);
    const Mat3 g_inverse = g.inverse();
    // The closed form from the sine and cosine of alpha, as FollowerStep gives them.
    const FollowerInputMap map(constants, eta[0], std::sin(eta[1]), std::cos(eta[1]));
    const double forward = RelativeError(ForwardMatrix(map), g);
    const double inverse = RelativeError(InverseMatrix(map), g_inverse);
    worst_forward = std::max(worst_forward, forward);
    worst_inverse = std::max(worst_inverse, inverse);
    ASSERT_LT(forward, 1e-13) << "d " << d << " eta " << eta.transpose();
    ASSERT_LT(inverse, 1e-12) << "d " << d << " eta " << eta.transpose();
    // Apply and Inverse on vectors, against the matrices.
    const Vec3 tau = UniformVec3(rng, -2.0, 2.0), v = UniformVec3(rng, -50.0, 50.0);
    ASSERT_LT((map.Apply(tau) - g * tau).norm(), 1e-13 * (g.norm() * tau.norm()));
    ASSERT_LT((map.Inverse(v) - g_inverse * v).norm(), 1e-12 * (g_inverse.norm() * v.norm()));
  }
  std::printf("follower input map, worst relative error: G %.2e, G^-1 %.2e\n", worst_forward,
              worst_inverse);
}

// The sine and cosine of alpha FollowerStep takes from sincos(theta_F) and the bearing's
// (dx, dy) / d, against sin and cos of the alpha of FormationCoordinates.
TEST(InputMap, AlphaByAngleAdditionIsSinCosOfAlpha) {
  std::mt19937 rng(kSeed + 303);
  for (int k = 0; k < 10000; ++k) {
    const Vec3 q_leader(Uniform(rng, -5, 5), Uniform(rng, -5, 5), Uniform(rng, -20, 20));
    const Vec3 q_follower(Uniform(rng, -5, 5), Uniform(rng, -5, 5), Uniform(rng, -20, 20));
    const Vec3 eta = FormationCoordinates(q_leader, q_follower);
    const double dx = q_leader.x() - q_follower.x(), dy = q_leader.y() - q_follower.y();
    const double s = std::sin(q_follower.z()), c = std::cos(q_follower.z());
    ASSERT_NEAR((s * dx - c * dy) / eta[0], std::sin(eta[1]), 1e-14);
    ASSERT_NEAR((c * dx + s * dy) / eta[0], std::cos(eta[1]), 1e-14);
  }
}

}  // namespace
}  // namespace convoy::control
