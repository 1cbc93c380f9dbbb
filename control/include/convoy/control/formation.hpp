#pragma once
// Leader-follower geometry, Eq. 3-8. eta = (d, alpha, theta_F):
//   d = |p_L - p_F|, beta = atan2(y_L - y_F, x_L - x_F), alpha = theta_F - beta.
#include <cmath>

#include "convoy/control/angles.hpp"
#include "convoy/control/omni_model.hpp"
#include "convoy/control/types.hpp"

namespace convoy::control {

// eta from the two poses (Eq. 3-5); alpha wrapped to (-pi, pi]. Inline: on every follower step.
inline Vec3 FormationCoordinates(const Vec3& q_leader, const Vec3& q_follower) {
  const double dx = q_leader.x() - q_follower.x();
  const double dy = q_leader.y() - q_follower.y();
  const double beta = std::atan2(dy, dx);  // bearing of the leader seen from the follower
  return Vec3(std::sqrt(dx * dx + dy * dy), WrapAngle(q_follower.z() - beta),
              q_follower.z());  // Eq. 3-5
}

// The follower pose at formation coordinates eta = (d, alpha, theta_F) from the leader's pose:
// the inverse of FormationCoordinates (Eq. 3-5), beta = theta_F - alpha,
// p_F = p_L - d (cos beta, sin beta).
inline Vec3 FollowerPoseAt(const Vec3& q_leader, const Vec3& eta) {
  const double beta = eta.z() - eta.y();
  return Vec3(q_leader.x() - eta.x() * std::cos(beta), q_leader.y() - eta.x() * std::sin(beta),
              eta.z());
}

// Coupling matrices of Eq. 7: eta'' = A_L q_L'' + A_F q_F'' + d(eta, eta').
// They depend on eta only through d and beta = theta_F - alpha.
Mat3 LeaderCoupling(const Vec3& eta);    // A_L
Mat3 FollowerCoupling(const Vec3& eta);  // A_F, det = -1/d
// A_F^-1 in closed form (det A_F = -1/d): rows (-c, -d s, d s), (-s, d c, -d c), (0, 0, 1),
// with c, s = cos, sin of beta = theta_F - alpha.
Mat3 FollowerCouplingInverse(const Vec3& eta);
// The same from d and the bearing's cosine and sine (cos beta = dx / d, sin beta = dy / d).
Mat3 FollowerCoupling(double d_m, double cos_beta, double sin_beta);
Mat3 FollowerCouplingInverse(double d_m, double cos_beta, double sin_beta);
Vec3 FormationDrift(const Vec3& eta, const Vec3& eta_dot);  // d(eta, eta')

// A_F M^-1 B(theta_F) (Eq. 8): the follower's input matrix in formation coordinates.
Mat3 FollowerInputMatrix(const OmniParams& follower, const Vec3& eta);

}  // namespace convoy::control
