// CyclePacer on a fake clock (ManualPacerClock): the work of a cycle is an advance of the clock, a
// sleep jumps it to the deadline, so cycles, overruns, cycle times and every wake-up time are exact.
// One loose smoke test on the wall clock (SteadyPacerClock) is left: it cannot run ahead of it.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <limits>

#include "dlomimic/error.hpp"
#include "dlomimic/execution/cycle_pacer.hpp"

namespace dlomimic {
namespace {

constexpr std::int64_t kMs = 1000000;  // [ns]

TEST(CyclePacer, OnAFakeClockEveryCycleWakesAtItsDeadline) {
  ManualPacerClock clock(1.0);
  CyclePacer pacer(0.002, 0.1, clock);
  for (int i = 1; i <= 50; ++i) {
    clock.advance(0.0005);  // the cycle's work
    ASSERT_TRUE(pacer.finish_cycle());
    ASSERT_EQ(clock.now_ns(), 1000 * kMs + i * 2 * kMs) << "cycle " << i;
  }
  const CycleTiming t = pacer.timing();
  EXPECT_EQ(t.cycles, 50);
  EXPECT_EQ(t.overruns, 0);
  EXPECT_EQ(clock.sleeps(), 50);
  EXPECT_DOUBLE_EQ(t.max_cycle, 0.0005);
  EXPECT_DOUBLE_EQ(t.p99_cycle, 0.0005);  // every cycle in the 500 us bin, bounded by the longest
  EXPECT_EQ(t.max_overrun, 0.0);
  EXPECT_EQ(t.last_overrun, 0.0);
}

TEST(CyclePacer, AnOverrunIsCountedNotCaughtUpAndFailsTheCycleOnlyBeyondMaxOverrun) {
  ManualPacerClock clock;
  CyclePacer pacer(0.002, 0.1, clock);
  clock.advance(0.003);  // 1 ms late: counted, within max_overrun
  EXPECT_TRUE(pacer.finish_cycle());
  EXPECT_EQ(clock.now_ns(), 3 * kMs);  // no sleep after a late cycle
  EXPECT_DOUBLE_EQ(pacer.last_overrun(), 0.001);
  EXPECT_TRUE(pacer.finish_cycle());  // on time: the next deadline is one period after the late end
  EXPECT_EQ(clock.now_ns(), 5 * kMs);
  EXPECT_EQ(pacer.last_overrun(), 0.0);
  clock.advance(0.102);  // exactly max_overrun late: still passes
  EXPECT_TRUE(pacer.finish_cycle());
  clock.advance(0.3);  // a 300 ms hiccup: 298 ms late
  EXPECT_FALSE(pacer.finish_cycle());
  const CycleTiming t = pacer.timing();
  EXPECT_EQ(t.cycles, 4);
  EXPECT_EQ(t.overruns, 3);
  EXPECT_DOUBLE_EQ(t.max_cycle, 0.3);
  EXPECT_DOUBLE_EQ(t.max_overrun, 0.298);
  EXPECT_DOUBLE_EQ(t.last_overrun, 0.298);
  EXPECT_EQ(clock.sleeps(), 1);
}

TEST(CyclePacer, StartAfterAPauseMakesTheNextCycleOnTime) {
  ManualPacerClock clock;
  CyclePacer pacer(0.001, 0.01, clock);
  EXPECT_TRUE(pacer.finish_cycle());
  clock.advance(5.0);  // the look of a grasp: not a control cycle
  pacer.start();
  EXPECT_TRUE(pacer.finish_cycle());
  EXPECT_EQ(clock.now_ns(), 5001 * kMs + kMs);
  EXPECT_EQ(pacer.timing().overruns, 0);
  EXPECT_EQ(pacer.timing().cycles, 2);
}

TEST(CyclePacer, P99IsTheBinEdgeBelowWhichNinetyNinePercentOfTheCyclesLie) {
  // 200 cycles: 198 of 200 us, 2 of 1.5 ms: 99 % (198 cycles) lie below the 201 us bin edge.
  ManualPacerClock clock;
  CyclePacer pacer(0.002, 0.1, clock);
  for (int i = 0; i < 200; ++i) {
    clock.advance(i < 2 ? 0.0015 : 0.0002);
    ASSERT_TRUE(pacer.finish_cycle());
  }
  EXPECT_DOUBLE_EQ(pacer.timing().p99_cycle, 0.000201);
  EXPECT_DOUBLE_EQ(pacer.timing().max_cycle, 0.0015);
  // A third long cycle: 197 short ones are less than 99 % of 201; the p99 is the longest cycle.
  clock.advance(0.0015);
  ASSERT_TRUE(pacer.finish_cycle());
  EXPECT_DOUBLE_EQ(pacer.timing().p99_cycle, 0.0015);
}

TEST(CyclePacer, PacesToTheWallClock) {
  // The loose smoke test of the real clock: it cannot run ahead of it. Nothing is asserted about
  // overruns: a loaded machine delays any sleep.
  using Clock = std::chrono::steady_clock;
  CyclePacer pacer(0.002, 10.0);
  const auto t0 = Clock::now();
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(pacer.finish_cycle());
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_GE(wall, 20 * 0.002 - 1e-4);
  EXPECT_EQ(pacer.timing().cycles, 20);
  EXPECT_LE(pacer.timing().p99_cycle, pacer.timing().max_cycle);
}

TEST(CyclePacer, BadParametersAreParameterErrors) {
  EXPECT_THROW(CyclePacer(0.0, 0.01), ParameterError);
  EXPECT_THROW(CyclePacer(0.001, -1.0), ParameterError);
  EXPECT_THROW(CyclePacer(1e7, 0.01), ParameterError);
  EXPECT_THROW(CyclePacer(std::numeric_limits<double>::quiet_NaN(), 0.01), ParameterError);
  EXPECT_THROW(ManualPacerClock(-1.0), ParameterError);
  ManualPacerClock clock;
  EXPECT_THROW(clock.advance(-0.001), ParameterError);
  EXPECT_THROW(clock.advance(std::numeric_limits<double>::infinity()), ParameterError);
  EXPECT_EQ(clock.now_ns(), 0);
}

}  // namespace
}  // namespace dlomimic
