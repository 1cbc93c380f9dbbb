// Formation geometry, Eq. 3-8: eta'' from finite differences along random smooth trajectories
// against A_L q_L'' + A_F q_F'' + d(eta, eta') (Eq. 7); det A_F = -1/d; Eq. 8's input matrix.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <array>
#include <cmath>
#include <random>

#include "convoy/control/angles.hpp"
#include "convoy/control/formation.hpp"
#include "convoy/control/omni_model.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using testing::kSeed;
using testing::Uniform;
using testing::UniformVec3;

// q(t) = offset + sum_k a_k sin(w_k t + p_k) per component, with exact derivatives.
class SmoothTrajectory {
 public:
  SmoothTrajectory(std::mt19937& rng, const Vec3& offset, const Vec3& amplitude) : offset_(offset) {
    for (auto& term : terms_) {
      term.amplitude = amplitude.cwiseProduct(UniformVec3(rng, -1.0, 1.0)) / kTerms;
      term.omega = UniformVec3(rng, 0.1, 2.0);
      term.phase = UniformVec3(rng, -kPi, kPi);
    }
  }
  Vec3 q(double t) const {
    Vec3 sum = offset_;
    for (const auto& term : terms_) {
      sum += term.amplitude.cwiseProduct((term.omega * t + term.phase).array().sin().matrix());
    }
    return sum;
  }
  Vec3 qdd(double t) const {
    Vec3 sum = Vec3::Zero();
    for (const auto& term : terms_) {
      sum -= term.amplitude.cwiseProduct(term.omega)
                 .cwiseProduct(term.omega)
                 .cwiseProduct((term.omega * t + term.phase).array().sin().matrix());
    }
    return sum;
  }

 private:
  static constexpr int kTerms = 3;
  struct Term {
    Vec3 amplitude, omega, phase;
  };
  Vec3 offset_;
  std::array<Term, kTerms> terms_;
};

// Difference of two eta values with the angle components taken the short way round.
Vec3 EtaDifference(const Vec3& later, const Vec3& earlier) {
  Vec3 difference = later - earlier;
  difference[1] = WrapAngle(difference[1]);
  difference[2] = WrapAngle(difference[2]);
  return difference;
}

TEST(Formation, CoordinatesFromPoses) {
  // Leader straight ahead along +y of a follower heading theta_F = 0.3: beta = pi/2.
  const Vec3 eta = FormationCoordinates(Vec3(1.0, 2.5, -1.0), Vec3(1.0, 0.5, 0.3));
  EXPECT_NEAR(eta[0], 2.0, 1e-15);
  EXPECT_NEAR(eta[1], 0.3 - kPi / 2, 1e-15);
  EXPECT_NEAR(eta[2], 0.3, 1e-15);
  // alpha is wrapped to (-pi, pi]: follower heading 3 rad, leader behind-left (beta = -3 rad).
  const Vec3 wrapped =
      FormationCoordinates(Vec3(std::cos(-3.0), std::sin(-3.0), 0.0), Vec3(0.0, 0.0, 3.0));
  EXPECT_NEAR(wrapped[1], 6.0 - 2.0 * kPi, 1e-12);
}

TEST(Formation, FollowerPoseAtIsTheInverseOfTheCoordinates) {
  std::mt19937 rng(kSeed + 11);
  std::uniform_real_distribution<double> position(-5.0, 5.0), angle(-3.1, 3.1), distance(0.1, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 leader(position(rng), position(rng), angle(rng));
    const Vec3 eta(distance(rng), angle(rng), angle(rng));
    const Vec3 follower = FollowerPoseAt(leader, eta);
    EXPECT_LT(EtaDifference(FormationCoordinates(leader, follower), eta).norm(), 1e-12) << trial;
    const Vec3 again = FollowerPoseAt(leader, FormationCoordinates(leader, follower));
    EXPECT_LT((again - follower).norm(), 1e-12) << trial;
  }
  // The paper's eta* = (0.4 m, pi/4, 0) behind a leader at the origin heading 0: beta = -pi/4,
  // the follower 0.4 m away towards (-1, +1) / sqrt 2.
  const Vec3 paper = FollowerPoseAt(Vec3::Zero(), Vec3(0.4, kPi / 4, 0.0));
  EXPECT_NEAR(paper[0], -0.4 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(paper[1], 0.4 / std::sqrt(2.0), 1e-15);
  EXPECT_EQ(paper[2], 0.0);
}

TEST(Formation, SecondDerivativeMatchesEquationSeven) {
  std::mt19937 rng(kSeed + 10);
  // Five-point stencils (truncation O(h^4)) with h = 1e-3 keep both truncation and rounding
  // near 1e-9; angle differences are taken relative to eta(t), the short way round.
  const double h = 1e-3;
  int samples = 0;
  for (int trajectory_trial = 0; trajectory_trial < 20; ++trajectory_trial) {
    // Leader around (1, 0.5) from the follower; headings swing by up to +-4 rad so that alpha
    // and theta_F cross +-pi along the way. d stays within [0.6, 1.7].
    const SmoothTrajectory leader(rng, Vec3(1.0, 0.5, 0.0), Vec3(0.2, 0.2, 4.0));
    const SmoothTrajectory follower(rng, Vec3::Zero(), Vec3(0.2, 0.2, 4.0));
    for (int sample = 0; sample < 50; ++sample) {
      const double t = Uniform(rng, 0.0, 20.0);
      const Vec3 eta = FormationCoordinates(leader.q(t), follower.q(t));
      auto offset = [&](int i) {  // eta(t + i h) - eta(t)
        return EtaDifference(FormationCoordinates(leader.q(t + i * h), follower.q(t + i * h)), eta);
      };
      const Vec3 eta_dot = (-offset(2) + 8 * offset(1) - 8 * offset(-1) + offset(-2)) / (12 * h);
      const Vec3 eta_ddot_fd =
          (-offset(2) + 16 * offset(1) + 16 * offset(-1) - offset(-2)) / (12 * h * h);
      const Vec3 eta_ddot_model = LeaderCoupling(eta) * leader.qdd(t) +
                                  FollowerCoupling(eta) * follower.qdd(t) +
                                  FormationDrift(eta, eta_dot);  // Eq. 7
      const double scale = 1.0 + eta_ddot_model.norm();
      ASSERT_LT((eta_ddot_fd - eta_ddot_model).norm(), 1e-6 * scale)
          << "t=" << t << " eta=" << eta.transpose() << "\nfinite differences "
          << eta_ddot_fd.transpose() << "\nEq. 7              " << eta_ddot_model.transpose();
      ++samples;
    }
  }
  EXPECT_EQ(samples, 1000);
}

TEST(Formation, FollowerCouplingDeterminantIsMinusInverseDistance) {
  std::mt19937 rng(kSeed + 11);
  for (int trial = 0; trial < 1000; ++trial) {
    const Vec3 eta(Uniform(rng, 1e-3, 10.0), Uniform(rng, -kPi, kPi), Uniform(rng, -10.0, 10.0));
    ASSERT_NEAR(FollowerCoupling(eta).determinant(), -1.0 / eta[0], 1e-12 / eta[0])
        << "eta=" << eta.transpose();
  }
}

TEST(Formation, FollowerInputMatrixIsEquationEight) {
  std::mt19937 rng(kSeed + 12);
  const OmniParams robot;
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 eta(Uniform(rng, 0.05, 5.0), Uniform(rng, -kPi, kPi), Uniform(rng, -kPi, kPi));
    const Mat3 expected =
        FollowerCoupling(eta) * MassMatrix(robot).inverse() * InputMatrix(robot, eta[2]);
    ASSERT_LT((FollowerInputMatrix(robot, eta) - expected).norm(), 1e-12 * expected.norm());
    // Invertible wherever d > 0: det = det A_F det M^-1 det B.
    ASSERT_GT(std::abs(FollowerInputMatrix(robot, eta).determinant()), 0.0);
  }
}

}  // namespace
}  // namespace convoy::control
