// The internal-force regulation of a Support (TaskRunnerParams::internal_force_band, issue 15 item
// 2) on its own against a spring tube: the analytic steady state and decay, the rate and offset
// limits, stability with an arm lag and F/T noise, the validation. In the TaskRunner (a hand-over
// carry stretching a spring tube between the hands of the fake robot): test_task_runner.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dlomimic/execution/internal_force_regulator.hpp"
#include "dlomimic/execution/task_runner.hpp"

namespace dlomimic {
namespace {

constexpr double kDt = 0.001;  // [s]

InternalForceBand band_on() {
  InternalForceBand band;
  band.enabled = true;
  return band;  // [-10, 10] N, gain 0.005 m/(N s), 0.1 m, 0.1 m/s
}

TEST(InternalForceRegulator, ASpringTubeSettlesOnTheBandEdgeWithTheOffsetOfHookesLaw) {
  // A tube of stiffness k stretched by s: f_int = k (s - d). Beyond the band the error decays by
  // (1 - dt gain k) per cycle (d' = gain (f - upper), not rate-limited here: 0.075 m/s), and the
  // steady state is f = upper with d = (k s - upper) / k.
  const InternalForceBand band = band_on();
  InternalForceRegulator regulator(band);
  const double k = 5000.0, s = 0.005;  // 25 N without regulation
  double f = k * s;
  const double ratio = 1.0 - kDt * band.gain * k;
  for (int n = 1; n <= 1000; ++n) {
    const double d = regulator.step(f, kDt);
    f = k * (s - d);
    ASSERT_NEAR(f - band.upper, (k * s - band.upper) * std::pow(ratio, n), 1e-9) << "cycle " << n;
  }
  EXPECT_NEAR(f, band.upper, 1e-9);
  EXPECT_NEAR(regulator.offset(), (k * s - band.upper) / k, 1e-12);
  // Inside the band the offset is kept (no decay), also at the other edge.
  const double kept = regulator.offset();
  for (double inside : {9.99, 0.0, -10.0}) EXPECT_EQ(regulator.step(inside, kDt), kept);
  // Not both holding (NaN) or no time: kept as well.
  EXPECT_EQ(regulator.step(std::nan(""), kDt), kept);
  EXPECT_EQ(regulator.step(500.0, 0.0), kept);
  // Compression beyond the lower edge moves the hand away (d decreases): by gain (f - lower) dt.
  EXPECT_NEAR(regulator.step(-14.0, kDt), kept - kDt * band.gain * 4.0, 1e-15);
  regulator.reset();
  EXPECT_EQ(regulator.offset(), 0.0);
  EXPECT_NEAR(regulator.peak_offset(), kept, 1e-12);  // the peak survives a reset
}

TEST(InternalForceRegulator, TheRateAndTheOffsetAreLimited) {
  const InternalForceBand band = band_on();
  InternalForceRegulator regulator(band);
  // 1000 N beyond the band would ask for 5 m/s: it moves at max_speed.
  for (int n = 1; n <= 500; ++n) ASSERT_NEAR(regulator.step(1010.0, kDt), n * band.max_speed * kDt, 1e-12);
  for (int n = 0; n < 1000; ++n) regulator.step(1010.0, kDt);
  EXPECT_DOUBLE_EQ(regulator.offset(), band.max_offset);
  EXPECT_DOUBLE_EQ(regulator.peak_offset(), band.max_offset);
  for (int n = 0; n < 3000; ++n) regulator.step(-1010.0, kDt);
  EXPECT_DOUBLE_EQ(regulator.offset(), -band.max_offset);
  // The displacement is d along the line towards the other hand.
  ArmState yielding, other;
  yielding.pose << 0.5, 0.1, 0.05, 1, 0, 0, 0;
  other.pose << 0.5, -0.3, 0.35, 1, 0, 0, 0;  // 0.5 m away
  EXPECT_TRUE(regulator.displacement(yielding, other).isApprox(-band.max_offset * Vector3(0, -0.8, 0.6), 1e-12));
  EXPECT_TRUE(regulator.displacement(yielding, yielding).isZero());
}

TEST(InternalForceRegulator, StaysStableWithAnArmLagAndTheNoiseOfA1kHzForceSensor) {
  // The hand follows the offset through a first-order lag T = 20 ms; the sensed f_int carries
  // Gaussian noise of 2 N per cycle. Loop damping ratio 1 / (2 sqrt(T gain k)) = 0.71 at
  // k = 5000 N/m: a 100 N start (rate-limited at first) settles into the band without
  // overshooting through it, and the hand then stays still (the noise inside the band does not
  // reach the integrator).
  const InternalForceBand band = band_on();
  InternalForceRegulator regulator(band);
  const double k = 5000.0, s = 0.02, lag = 0.02;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 2.0);
  double x = 0.0, lowest = 1e9;
  std::vector<double> late;
  for (int n = 0; n < 4000; ++n) {
    const double f = k * (s - x);
    lowest = std::min(lowest, f);
    const double d = regulator.step(f + noise(rng), kDt);
    x += kDt / lag * (d - x);
    if (n >= 3000) late.push_back(x);
  }
  EXPECT_GT(lowest, band.lower);                 // never pushed through the band into compression
  EXPECT_LE(k * (s - x), band.upper + 1.0);      // settled on (or inside) the upper edge
  EXPECT_GE(k * (s - x), band.upper - 6.0);
  const auto [lo, hi] = std::minmax_element(late.begin(), late.end());
  EXPECT_LT(*hi - *lo, 5e-4);                    // the last second: still within 0.5 mm
}

TEST(InternalForceBand, RejectsABadBandNamingTheField) {
  const auto message = [](const InternalForceBand& band) {
    TaskRunnerParams params;
    params.internal_force_band = band;
    try {
      params.validate();
    } catch (const ParameterError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  InternalForceBand band;
  EXPECT_EQ(message(band), "no error");  // disabled defaults are valid
  band.upper = -20.0;
  EXPECT_EQ(message(band), "TaskRunnerParams.internal_force_band.upper must be finite and >= lower (-10 N), got -20");
  band = InternalForceBand();
  band.lower = NAN;
  EXPECT_EQ(message(band), "TaskRunnerParams.internal_force_band.lower must be finite [N], got nan");
  band = InternalForceBand();
  band.gain = 0.0;
  EXPECT_EQ(message(band), "TaskRunnerParams.internal_force_band.gain must be finite and > 0 m/(N s), got 0");
  band = InternalForceBand();
  band.max_offset = -0.1;
  EXPECT_EQ(message(band), "TaskRunnerParams.internal_force_band.max_offset must be finite and > 0 m, got -0.1");
  band = InternalForceBand();
  band.max_speed = INFINITY;
  EXPECT_EQ(message(band), "TaskRunnerParams.internal_force_band.max_speed must be finite and > 0 m/s, got inf");
}

}  // namespace
}  // namespace dlomimic
