#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "allocation_counter.hpp"
#include "dlomimic/control/passivity.hpp"
#include "dlomimic/control/variable_admittance.hpp"

using namespace dlomimic;

namespace {

AdmittanceParams gains(double p_m, double p_d, double p_k) {
  AdmittanceParams params;
  params.p_m = p_m;
  params.p_d = p_d;
  params.p_k = p_k;
  return params;
}

// The pushes: 150 N for 0.6 s every 2 s, the direction turning at 0.7 rad/s.
Vector6 push(double t) {
  Vector6 wrench = Vector6::Zero();
  if (std::fmod(t, 2.0) < 0.6) wrench.head<3>() << 150.0 * std::cos(0.7 * t), 150.0 * std::sin(0.7 * t), 0.0;
  return wrench;
}

}  // namespace

TEST(Passivity, StiffnessPotentialByMidpointQuadrature) {
  const AdmittanceParams params = gains(100.0, 500.0, 1000.0);  // saturates at s = 0.36 m
  for (const double s : {0.0, 0.1, 0.36, 0.8}) {
    double integral = 0.0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      const double t = (i + 0.5) * s / n;
      integral += std::max(params.k_min, params.k - params.p_k * t) * t * s / n;
    }
    EXPECT_NEAR(stiffness_potential(params, s), integral, 1e-8) << s;
  }
}

TEST(Passivity, BoundIsTwoDMinOverPmWhenDIsTwiceDMin) {
  EXPECT_DOUBLE_EQ(passivity_bound(gains(100.0, 500.0, 1000.0)), 6.0);
  EXPECT_DOUBLE_EQ(passivity_bound(gains(2500.0, 0.0, 0.0)), 0.24);
  EXPECT_EQ(passivity_bound(gains(0.0, 500.0, 1000.0)), std::numeric_limits<double>::infinity());
  AdmittanceParams equal = gains(100.0, 0.0, 0.0);
  equal.d_min = equal.d;  // interior worst direction a^2 = 2/3: 3 sqrt(3/2) / 2 * d_min / p_m
  EXPECT_NEAR(passivity_bound(equal), 1.5 * std::sqrt(1.5) * 600.0 / 100.0, 1e-12);
}

TEST(Passivity, DiscreteBalanceClosesInBothModes) {
  for (const PassivityMode mode : {PassivityMode::Off, PassivityMode::Tank}) {
    AdmittanceParams params = gains(20000.0, 500.0, 1000.0);
    params.passivity = mode;
    VariableAdmittance admittance(params);
    Vector7 rest;
    rest << 0, 0, 0, 1, 0, 0, 0;
    admittance.reset(rest);
    Vector7 cmd;
    double worst = 0.0, withheld = 0.0;
    for (int i = 0; i < 6000; ++i) {
      ASSERT_EQ(admittance.step(rest, Vector6::Zero(), push(1e-3 * i), 1e-3, cmd), Status::Ok);
      const EnergyAccount& a = admittance.energy();
      const double residual = a.storage - a.storage_previous -
                              1e-3 * (a.power_port + a.power_reference - a.power_dissipated +
                                      a.power_gain - a.power_numerical);
      worst = std::max(worst, std::abs(residual) / (1.0 + a.storage));  // rounding, relative
      withheld += a.withheld;
      if (mode == PassivityMode::Tank) {
        EXPECT_GE(a.tank, params.tank_min);
        EXPECT_LE(a.tank, params.tank_max);
      } else {
        EXPECT_TRUE(std::isnan(a.tank));
      }
    }
    EXPECT_LT(worst, 1e-10);
    EXPECT_EQ(withheld > 0.0, mode == PassivityMode::Tank);
  }
}

TEST(Passivity, TankStepsNeverAllocateAlsoWhenWithholding) {
  AdmittanceParams params = gains(20000.0, 500.0, 1000.0);
  params.passivity = PassivityMode::Tank;
  VariableAdmittance admittance(params);
  Vector7 rest;
  rest << 0, 0, 0, 1, 0, 0, 0;
  Vector7 cmd;
  double withheld = 0.0;
  long count = 0;
  {
    dlomimic::testing::CountAllocations counter;
    admittance.reset(rest);
    for (int i = 0; i < 3000; ++i) {
      admittance.step(rest, Vector6::Zero(), push(1e-3 * i), 1e-3, cmd);
      withheld += admittance.energy().withheld;
    }
    count = counter.count();
  }
  EXPECT_GT(withheld, 0.0);  // the Cholesky path ran
  EXPECT_EQ(count, 0);
}
