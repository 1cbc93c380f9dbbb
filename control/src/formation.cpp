#include "convoy/control/formation.hpp"

#include <cmath>

#include "convoy/control/angles.hpp"

namespace convoy::control {

Mat3 LeaderCoupling(const Vec3& eta) {
  const double d = eta[0];
  const double beta = eta[2] - eta[1];
  const double c = std::cos(beta), s = std::sin(beta);
  Mat3 a;
  a << c, s, 0.0,          //
      s / d, -c / d, 0.0,  //
      0.0, 0.0, 0.0;
  return a;  // A_L, Eq. 7
}

Mat3 FollowerCoupling(const Vec3& eta) {
  const double beta = eta[2] - eta[1];
  return FollowerCoupling(eta[0], std::cos(beta), std::sin(beta));
}

Mat3 FollowerCoupling(double d, double c, double s) {
  Mat3 a;
  a << -c, -s, 0.0,        //
      -s / d, c / d, 1.0,  //
      0.0, 0.0, 1.0;
  return a;  // A_F, Eq. 7
}

Mat3 FollowerCouplingInverse(const Vec3& eta) {
  const double beta = eta[2] - eta[1];
  return FollowerCouplingInverse(eta[0], std::cos(beta), std::sin(beta));
}

Mat3 FollowerCouplingInverse(double d, double c, double s) {
  Mat3 a;
  a << -c, -d * s, d * s,  //
      -s, d * c, -d * c,   //
      0.0, 0.0, 1.0;
  return a;
}

Vec3 FormationDrift(const Vec3& eta, const Vec3& eta_dot) {
  const double d = eta[0];
  const double d_dot = eta_dot[0];
  const double beta_dot = eta_dot[2] - eta_dot[1];                        // theta_F' - alpha'
  return Vec3(d * beta_dot * beta_dot, 2.0 * d_dot * beta_dot / d, 0.0);  // d(eta, eta'), Eq. 7
}

Mat3 FollowerInputMatrix(const OmniParams& follower, const Vec3& eta) {
  const Vec3 inverse_mass = MassDiagonal(follower).cwiseInverse();
  return FollowerCoupling(eta) * inverse_mass.asDiagonal() *
         InputMatrix(follower, eta[2]);  // Eq. 8
}

}  // namespace convoy::control
