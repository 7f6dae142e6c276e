#include <benchmark/benchmark.h>

#include "dlomimic/math/so3.hpp"

using namespace dlomimic;

static void BM_OrientationError(benchmark::State& state) {
  const Quaternion q(Eigen::AngleAxisd(0.3, Vector3(1, 2, 3).normalized()));
  const Quaternion q_d(Eigen::AngleAxisd(0.1, Vector3::UnitZ()));
  for (auto _ : state) benchmark::DoNotOptimize(orientation_error(q, q_d));
}
BENCHMARK(BM_OrientationError);
