// The GPIO observer (Eq. 10-12, 17-19): gains from poles, the exact ZOH discretisation against
// integration of the continuous observer, convergence of the estimates on the true error
// dynamics e'' = u + Psi(t), and the documented divergence of forward Euler at 100 Hz.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

#include "convoy/control/gpio.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using testing::kSeed;
using testing::Uniform;

GpioPoles Poles(double p, double z, double w) {
  GpioPoles poles;
  poles.p = Vec3::Constant(p);
  poles.z = Vec3::Constant(z);
  poles.w = Vec3::Constant(w);
  return poles;
}

const GpioPoles kLeaderPoles = Poles(120.0, 2.0, 30.0);    // P_L, Z_L, W_L (Section 5.1)
const GpioPoles kFollowerPoles = Poles(120.0, 3.0, 60.0);  // P_eta, Z_eta, W_eta

// Continuous observer error dynamics of one axis, x = (e_hat1, e_hat2, z_hat):
// x' = A x + g_e e + g_u u (Eq. 10-12), written out from the equations, not from gpio.cpp.
Eigen::Matrix3d ObserverMatrix(const GpioGains& gains, int axis) {
  Eigen::Matrix3d a;
  a << -gains.lambda2[axis], 1, 0,  //
      -gains.lambda1[axis], 0, 1,   //
      -gains.lambda0[axis], 0, 0;
  return a;
}

double SpectralRadius(const Eigen::Matrix3d& m) {
  return Eigen::EigenSolver<Eigen::Matrix3d>(m).eigenvalues().cwiseAbs().maxCoeff();
}

TEST(Gpio, GainsFromPolesMatchHandExpandedPolynomial) {
  // (s + 120)(s^2 + 2*2*30 s + 30^2) = s^3 + 240 s^2 + 15300 s + 108000.
  const GpioGains leader = GainsFromPoles(kLeaderPoles);
  EXPECT_EQ(leader.lambda2, Vec3::Constant(240.0));
  EXPECT_EQ(leader.lambda1, Vec3::Constant(15300.0));
  EXPECT_EQ(leader.lambda0, Vec3::Constant(108000.0));
  // (s + 120)(s^2 + 2*3*60 s + 60^2) = s^3 + 480 s^2 + 46800 s + 432000.
  const GpioGains follower = GainsFromPoles(kFollowerPoles);
  EXPECT_EQ(follower.lambda2, Vec3::Constant(480.0));
  EXPECT_EQ(follower.lambda1, Vec3::Constant(46800.0));
  EXPECT_EQ(follower.lambda0, Vec3::Constant(432000.0));
  // Axes are independent.
  GpioPoles mixed;
  mixed.p = Vec3(1, 2, 3);
  mixed.z = Vec3(0.5, 1, 2);
  mixed.w = Vec3(4, 5, 6);
  const GpioGains g = GainsFromPoles(mixed);
  EXPECT_EQ(g.lambda2, Vec3(2 * 0.5 * 4 + 1, 2 * 1 * 5 + 2, 2 * 2 * 6 + 3));
  EXPECT_EQ(g.lambda1, Vec3(1 * 2 * 0.5 * 4 + 16, 2 * 2 * 1 * 5 + 25, 3 * 2 * 2 * 6 + 36));
  EXPECT_EQ(g.lambda0, Vec3(1 * 16, 2 * 25, 3 * 36));
}

TEST(Gpio, ObserverPolesAreThePlacedOnes) {
  // Eigenvalues of A are the roots -P and -Z W +- W sqrt(Z^2 - 1) for random poles.
  std::mt19937 rng(kSeed + 20);
  for (int trial = 0; trial < 100; ++trial) {
    const double p = Uniform(rng, 1.0, 300.0), z = Uniform(rng, 1.05, 4.0),
                 w = Uniform(rng, 1.0, 100.0);
    const Eigen::Matrix3d a = ObserverMatrix(GainsFromPoles(Poles(p, z, w)), 0);
    Eigen::Vector3d eigenvalues = Eigen::EigenSolver<Eigen::Matrix3d>(a).eigenvalues().real();
    std::sort(eigenvalues.begin(), eigenvalues.end());
    Eigen::Vector3d expected(-p, -z * w - w * std::sqrt(z * z - 1),
                             -z * w + w * std::sqrt(z * z - 1));
    std::sort(expected.begin(), expected.end());
    ASSERT_LT((eigenvalues - expected).norm(), 1e-6 * expected.norm())
        << "P=" << p << " Z=" << z << " W=" << w;
  }
}

TEST(Gpio, PolesValidateRejectsNonPositive) {
  EXPECT_NO_THROW(kLeaderPoles.Validate());
  GpioPoles bad = kLeaderPoles;
  bad.w[1] = 0.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad = kLeaderPoles;
  bad.p[2] = std::nan("");
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  EXPECT_THROW(Discretise(GainsFromPoles(kLeaderPoles), 0.0, {}), std::invalid_argument);
  EXPECT_THROW(Discretise(GainsFromPoles(kLeaderPoles), -0.01, {}), std::invalid_argument);
}

// Fine RK4 of x' = A x + b with b constant.
Eigen::Vector3d IntegrateRk4(const Eigen::Matrix3d& a, const Eigen::Vector3d& b, Eigen::Vector3d x,
                             double duration, int steps) {
  const double h = duration / steps;
  auto f = [&](const Eigen::Vector3d& s) -> Eigen::Vector3d { return a * s + b; };
  for (int i = 0; i < steps; ++i) {
    const Eigen::Vector3d k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2),
                          k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

TEST(Gpio, ZeroOrderHoldIsTheExactFlowOfTheContinuousObserver) {
  for (const GpioPoles& poles : {kLeaderPoles, kFollowerPoles}) {
    for (double dt : {0.01, 0.005}) {
      const GpioGains gains = GainsFromPoles(poles);
      const DiscreteGpio gpio = Discretise(gains, dt, {false, false, false});
      for (int axis = 0; axis < 3; ++axis) {
        const Eigen::Matrix3d a = ObserverMatrix(gains, axis);
        const Eigen::Vector3d g_e(gains.lambda2[axis], gains.lambda1[axis], gains.lambda0[axis]);
        // Columns of phi = exp(A dt) from the homogeneous system started at unit vectors.
        for (int column = 0; column < 3; ++column) {
          const Eigen::Vector3d flow =
              IntegrateRk4(a, Eigen::Vector3d::Zero(), Eigen::Vector3d::Unit(column), dt, 2000);
          const double scale = flow.norm() + gpio.phi[axis].col(column).norm();
          ASSERT_LT((gpio.phi[axis].col(column) - flow).norm(), 1e-9 * scale)
              << "dt=" << dt << " axis " << axis << " column " << column << "\nphi\n"
              << gpio.phi[axis] << "\nRK4 " << flow.transpose();
        }
        // Input columns: the response from rest to e = 1 (resp. u = 1) held over the step.
        const Eigen::Vector3d from_e = IntegrateRk4(a, g_e, Eigen::Vector3d::Zero(), dt, 2000);
        const Eigen::Vector3d from_u =
            IntegrateRk4(a, Eigen::Vector3d::UnitY(), Eigen::Vector3d::Zero(), dt, 2000);
        ASSERT_LT((gpio.gamma_e[axis] - from_e).norm(), 1e-9 * from_e.norm());
        ASSERT_LT((gpio.gamma_u[axis] - from_u).norm(), 1e-9 * from_u.norm());
        ASSERT_LT(SpectralRadius(gpio.phi[axis]), 1.0);
      }
    }
  }
}

constexpr double kDiverged = std::numeric_limits<double>::infinity();

struct EstimationResiduals {
  double e_hat1 = 0, e_hat2 = 0, z_hat = 0;  // max abs residual over the measured window
  double initial_z_hat = 0;                  // |z_hat - Psi| right after the first step
  double max_estimate = 0;                   // max |x| seen (blow-up detector)
};

// True error dynamics e'' = u + Psi(t) per axis (Psi: the paper's psi_L as a smooth
// disturbance), integrated by RK4 at 100 substeps per control step, with a known input u held
// over each step: a stabilising feedback on the true error plus a chirp, so that e stays
// bounded but keeps moving. The observer only sees e_k and u_k at the control rate.
EstimationResiduals RunObserver(const GpioPoles& poles, double dt, Discretisation method,
                                double duration_s, double window_start_s) {
  const DiscreteGpio gpio = Discretise(GainsFromPoles(poles), dt, {false, false, false}, method);
  auto psi = [](double t) { return testing::PaperLeaderDisturbance(t); };
  Vec3 e(0.3, -0.2, 0.1), e_dot(0.0, 0.5, -0.5);
  GpioState state;
  ResetGpio(state, e);
  EstimationResiduals residuals;
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  const int substeps = 100;
  const double h = dt / substeps;
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    const Vec3 u = -25.0 * e - 10.0 * e_dot + Vec3::Constant(0.5 * std::sin(0.5 * t * t));
    StepGpio(gpio, state, e, u);
    for (int i = 0; i < substeps; ++i) {  // RK4 on (e, e') with u held
      const double ts = t + i * h;
      const Vec3 a1 = u + psi(ts), v1 = e_dot;
      const Vec3 a2 = u + psi(ts + h / 2), v2 = e_dot + h / 2 * a1;
      const Vec3 a3 = u + psi(ts + h / 2), v3 = e_dot + h / 2 * a2;
      const Vec3 a4 = u + psi(ts + h), v4 = e_dot + h * a3;
      e += h / 6 * (v1 + 2 * v2 + 2 * v3 + v4);
      e_dot += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    }
    // The state after StepGpio is the estimate at t_{k+1}.
    const double t_next = (k + 1) * dt;
    residuals.max_estimate =
        std::max({residuals.max_estimate, state.e_hat1.cwiseAbs().maxCoeff(),
                  state.e_hat2.cwiseAbs().maxCoeff(), state.z_hat.cwiseAbs().maxCoeff()});
    if (!std::isfinite(residuals.max_estimate) || residuals.max_estimate > 1e12) {
      residuals.e_hat1 = residuals.e_hat2 = residuals.z_hat = kDiverged;  // blew up
      break;
    }
    if (k == 0) residuals.initial_z_hat = (state.z_hat - psi(t_next)).cwiseAbs().maxCoeff();
    if (t_next >= window_start_s) {
      residuals.e_hat1 = std::max(residuals.e_hat1, (state.e_hat1 - e).cwiseAbs().maxCoeff());
      residuals.e_hat2 = std::max(residuals.e_hat2, (state.e_hat2 - e_dot).cwiseAbs().maxCoeff());
      residuals.z_hat =
          std::max(residuals.z_hat, (state.z_hat - psi(t_next)).cwiseAbs().maxCoeff());
    }
  }
  return residuals;
}

TEST(Gpio, EstimatesConvergeForPaperGainsAtHundredAndTwoHundredHertz) {
  const struct {
    const char* name;
    GpioPoles poles;
  } cases[] = {{"leader", kLeaderPoles}, {"follower", kFollowerPoles}};
  for (const auto& c : cases) {
    for (double dt : {0.01, 0.005}) {
      const EstimationResiduals r =
          RunObserver(c.poles, dt, Discretisation::kExactZeroOrderHold, 6.0, 3.0);
      std::printf(
          "[ measured ] GPIO %-8s dt=%.3f s: max |e_hat1-e|=%.2e  |e_hat2-e'|=%.2e  "
          "|z_hat-Psi|=%.2e (initial %.2f)\n",
          c.name, dt, r.e_hat1, r.e_hat2, r.z_hat, r.initial_z_hat);
      // The residuals are set by sampling: the observer holds e_k over the step (ZOH), so
      // e_hat1 lags e by about dt/2 * e'. They halve with dt. Measured at dt 0.01 (leader,
      // follower): 4.7e-4, 5.6e-4 | 9.1e-3, 2.1e-2 | 0.12, 0.23; at dt 0.005 about half.
      EXPECT_LT(r.e_hat1, 0.1 * dt) << c.name << " dt=" << dt;
      EXPECT_LT(r.e_hat2, 3.0 * dt) << c.name << " dt=" << dt;
      EXPECT_LT(r.z_hat, 40.0 * dt) << c.name << " dt=" << dt;
      EXPECT_GT(r.initial_z_hat, 1.0);  // it really started far off
    }
  }
}

TEST(Gpio, ForwardEulerDivergesForFollowerGainsAtHundredHertz) {
  // Documented contrast: the follower's fast pole (about -350 rad/s) gives |1 + p dt| = 2.5.
  const DiscreteGpio euler = Discretise(GainsFromPoles(kFollowerPoles), 0.01, {false, false, false},
                                        Discretisation::kForwardEuler);
  const double radius = SpectralRadius(euler.phi[0]);
  std::printf("[ measured ] forward Euler follower dt=0.01: spectral radius %.3f\n", radius);
  EXPECT_GT(radius, 2.0);
  const EstimationResiduals r =
      RunObserver(kFollowerPoles, 0.01, Discretisation::kForwardEuler, 6.0, 3.0);
  EXPECT_GT(r.max_estimate, 1e6) << "the forward-Euler observer did not blow up";
  EXPECT_EQ(r.z_hat, kDiverged);
  // The leader gains happen to be stable under forward Euler at 100 Hz (poles -120, -112, -8).
  const DiscreteGpio leader_euler = Discretise(
      GainsFromPoles(kLeaderPoles), 0.01, {false, false, false}, Discretisation::kForwardEuler);
  EXPECT_LT(SpectralRadius(leader_euler.phi[0]), 1.0);
}

TEST(Gpio, ResetStartsAtTheMeasurement) {
  GpioState state;
  state.e_hat2 = Vec3::Constant(5.0);
  state.z_hat = Vec3::Constant(-5.0);
  ResetGpio(state, Vec3(0.1, 0.2, 0.3));
  EXPECT_TRUE(state.initialised);
  EXPECT_EQ(state.e_hat1, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(state.e_hat2, Vec3::Zero());
  EXPECT_EQ(state.z_hat, Vec3::Zero());
}

}  // namespace
}  // namespace convoy::control
