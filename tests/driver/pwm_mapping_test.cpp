// Eq. 22 (PWM = 72.7802 tau + 10.917 sign(tau)) and the simulated board's inverse.
#include "convoy/driver/pwm_mapping.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace convoy::driver {
namespace {

TEST(PwmMapping, IsThePapersEquation22RoundedAndClamped) {
  const PwmMapping paper;
  EXPECT_EQ(TorqueToPwm(paper, 0.0), 0);
  EXPECT_EQ(TorqueToPwm(paper, 1.0), 84);  // 72.7802 + 10.917 = 83.70
  EXPECT_EQ(TorqueToPwm(paper, -1.0), -84);
  EXPECT_EQ(TorqueToPwm(paper, 0.5), 47);    // 36.39 + 10.917 = 47.31
  EXPECT_EQ(TorqueToPwm(paper, 1e-9), 11);   // the dead-zone offset alone
  EXPECT_EQ(TorqueToPwm(paper, 10.0), 255);  // clamped to the board's range
  EXPECT_EQ(TorqueToPwm(paper, -10.0), -255);
  EXPECT_EQ(TorqueToPwm(paper, std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(TorqueToPwm(paper, std::numeric_limits<double>::infinity()), 0);
}

TEST(PwmMapping, TheInverseRecoversTheTorqueToHalfAPwmStep) {
  const PwmMapping paper;
  const double quantum_nm = 0.5 / paper.gain_pwm_per_nm;
  for (double tau = -MaxTorqueNm(paper); tau <= MaxTorqueNm(paper); tau += 0.0137) {
    const int pwm = TorqueToPwm(paper, tau);
    const double back = PwmToTorque(paper, pwm);
    EXPECT_NEAR(back, tau, quantum_nm + 1e-12) << "tau " << tau << " pwm " << pwm;
    if (tau != 0.0) {
      EXPECT_EQ(std::signbit(back), std::signbit(tau)) << "tau " << tau;
    }
  }
}

TEST(PwmMapping, TheInverseIsMonotoneAndZeroInTheDeadZone) {
  const PwmMapping paper;
  for (int pwm = -10; pwm <= 10; ++pwm) EXPECT_EQ(PwmToTorque(paper, pwm), 0.0) << pwm;
  double previous = PwmToTorque(paper, -paper.max_pwm);
  for (int pwm = -paper.max_pwm + 1; pwm <= paper.max_pwm; ++pwm) {
    const double tau = PwmToTorque(paper, pwm);
    EXPECT_GE(tau, previous) << pwm;
    previous = tau;
  }
  EXPECT_EQ(PwmToTorque(paper, 1000), PwmToTorque(paper, paper.max_pwm));  // clamped first
  EXPECT_NEAR(PwmToTorque(paper, paper.max_pwm), MaxTorqueNm(paper), 1e-15);
}

TEST(PwmMapping, PerRobotCoefficientsAreValidatedByName) {
  PwmMapping mapping;
  EXPECT_NO_THROW(mapping.Validate());
  mapping.gain_pwm_per_nm = -1.0;
  EXPECT_THROW(
      {
        try {
          mapping.Validate();
        } catch (const std::invalid_argument& e) {
          EXPECT_STREQ(e.what(), "gain_pwm_per_nm: expected a finite number > 0, got -1");
          throw;
        }
      },
      std::invalid_argument);
  mapping = PwmMapping{};
  mapping.dead_zone_pwm = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(mapping.Validate(), std::invalid_argument);
  mapping = PwmMapping{};
  mapping.max_pwm = 0;
  EXPECT_THROW(mapping.Validate(), std::invalid_argument);
  mapping = PwmMapping{};
  mapping.dead_zone_pwm = 300.0;
  EXPECT_THROW(mapping.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace convoy::driver
