#include <benchmark/benchmark.h>

#include "dlomimic/math/so3.hpp"

using namespace dlomimic;

static void BM_OrientationError(benchmark::State& state) {
  const Quaternion q(Eigen::AngleAxisd(0.3, Vector3(1, 2, 3).normalized()));
  const Quaternion q_d(Eigen::AngleAxisd(0.1, Vector3::UnitZ()));
  for (auto _ : state) benchmark::DoNotOptimize(orientation_error(q, q_d));
}
BENCHMARK(BM_OrientationError);

// ---- the control core ------------------------------------------------------------------------
#include "dlomimic/control/haptic_primitive.hpp"

namespace {

// A helix with a rotating end-effector, long enough never to finish during a run.
Trajectory bench_trajectory(int T) {
  Eigen::MatrixXd poses(T, 7), wrenches = Eigen::MatrixXd::Zero(T, 6);
  for (int i = 0; i < T; ++i) {
    const double t = 1e-3 * i;
    poses.row(i) << 0.5 + 0.05 * std::cos(t), 0.05 * std::sin(t), 0.3 + 0.01 * t,
        std::cos(0.05 * t), 0.0, 0.0, std::sin(0.05 * t);
    wrenches(i, 2) = -2.0;
  }
  return Trajectory(poses, wrenches, 1e-3);
}

Vector6 bench_wrench() {
  Vector6 w;
  w << 0.0, 3.0, 4.0, 0.2, 0.0, 0.0;
  return w;
}

}  // namespace

static void BM_AdaptedGains(benchmark::State& state) {
  const AdmittanceParams params = AdmittanceParams::paper("normal");
  Vector3 e(0.01, -0.02, 0.005);
  for (auto _ : state) {
    benchmark::DoNotOptimize(e);
    benchmark::DoNotOptimize(adapted_gains(params, e));
  }
}
BENCHMARK(BM_AdaptedGains);

static void BM_VariableAdmittanceStep(benchmark::State& state) {
  VariableAdmittance admittance(AdmittanceParams::paper("normal"));
  Vector7 pose_d;
  pose_d << 0.01, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0;
  Vector7 cmd;
  const Vector6 wrench = bench_wrench();
  for (auto _ : state) {
    admittance.step(pose_d, Vector6::Zero(), wrench, 1e-3, cmd);
    benchmark::DoNotOptimize(cmd);
  }
}
BENCHMARK(BM_VariableAdmittanceStep);

static void BM_TrajectorySample(benchmark::State& state) {
  const Trajectory trajectory = bench_trajectory(1000);
  Vector7 pose;
  Vector6 wrench;
  double tau = 0.0;
  for (auto _ : state) {
    trajectory.sample(tau, pose, wrench);
    benchmark::DoNotOptimize(pose);
    tau = tau > 998.0 ? 0.0 : tau + 1.1;
  }
}
BENCHMARK(BM_TrajectorySample);

static void BM_HapticPrimitiveStep(benchmark::State& state) {
  const Vector6 wrench = bench_wrench();
  HapticPrimitive primitive(bench_trajectory(20000), AdmittanceParams::paper("normal"), TimeWarp(),
                            1);
  Vector7 cmd;
  for (auto _ : state) {
    if (primitive.finished()) {
      state.PauseTiming();
      primitive.reset(primitive.trajectory().poses().row(0).transpose());
      state.ResumeTiming();
    }
    primitive.step(wrench, 1e-3, cmd);
    benchmark::DoNotOptimize(cmd);
  }
}
BENCHMARK(BM_HapticPrimitiveStep);
