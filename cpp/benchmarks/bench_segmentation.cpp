#include <benchmark/benchmark.h>

#include <cmath>

#include "dlomimic/planning/segmentation.hpp"

using namespace dlomimic;

// The segmentation of a 120 s demonstration at 1 kHz (120001 samples) with the paper's grasp
// sequence: ten grasp events, an approach motion before each close (target: under 5 ms).
static void BM_Segment120sDemonstration(benchmark::State& state) {
  const double dt = 1e-3;
  const Eigen::Index n = 120001;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * dt);
  Eigen::VectorXd y[2] = {Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)};
  PositionSeries pos[2] = {PositionSeries::Zero(n, 3), PositionSeries::Zero(n, 3)};
  // (arm, close, open) holding phases of the paper's sequence.
  const double holds[][3] = {{0, 10, 30}, {1, 20, 45}, {1, 55, 72}, {0, 65, 88}, {1, 80, 105}};
  for (const auto& h : holds) {
    const int arm = static_cast<int>(h[0]);
    for (Eigen::Index k = 0; k < n; ++k) {
      if (t[k] >= h[1] && t[k] < h[2]) y[arm][k] = 0.3 + 0.4 * arm;
    }
  }
  for (int arm = 0; arm < 2; ++arm) {
    for (Eigen::Index k = 1; k < n; ++k) {
      // Moving 0.1 m/s except in the second before each close, with a slow wobble.
      double speed = 0.1;
      for (const auto& h : holds)
        if (static_cast<int>(h[0]) == arm && t[k] >= h[1] - 1.0 && t[k] < h[1]) speed = 0.0;
      pos[arm](k, 0) = pos[arm](k - 1, 0) + speed * dt;
      pos[arm](k, 1) = 0.01 * std::sin(t[k]);
    }
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(segment(t, y[0], y[1], pos[0], pos[1]));
  }
  state.counters["samples"] = static_cast<double>(n);
}
BENCHMARK(BM_Segment120sDemonstration)->Unit(benchmark::kMillisecond);
