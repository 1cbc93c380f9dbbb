// Uses the installed convoy::control: the paper's formation coordinates (Eq. 3-5) of a known
// geometry, and the follower coupling A_F (Eq. 7) against its closed-form inverse.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "convoy/control/formation.hpp"

int main() {
  using convoy::control::Vec3;
  const double d_m = 0.4, beta_rad = std::numbers::pi / 4, theta_f_rad = std::numbers::pi / 2;
  const Vec3 follower(0.0, 0.0, theta_f_rad);
  const Vec3 leader(d_m * std::cos(beta_rad), d_m * std::sin(beta_rad), 0.0);
  const Vec3 eta = convoy::control::FormationCoordinates(leader, follower);
  const double identity_error =
      (convoy::control::FollowerCoupling(eta) * convoy::control::FollowerCouplingInverse(eta) -
       convoy::control::Mat3::Identity())
          .norm();
  std::printf("eta = (%.12f m, %.12f rad, %.12f rad), |A_F A_F^-1 - I| = %.3g\n", eta[0], eta[1],
              eta[2], identity_error);
  const bool ok = std::abs(eta[0] - d_m) < 1e-12 &&
                  std::abs(eta[1] - (theta_f_rad - beta_rad)) < 1e-12 &&
                  std::abs(eta[2] - theta_f_rad) < 1e-12 && identity_error < 1e-12;
  if (!ok) std::fprintf(stderr, "convoy_consumer: expected eta = (0.4, pi/4, pi/2)\n");
  return ok ? 0 : 1;
}
