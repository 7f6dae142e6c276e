#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/control/time_warp.hpp"

using namespace dlomimic;

TEST(TimeWarp, FollowsEquationFour) {
  TimeWarp warp;  // 1.2, 0.2, 10 (Sec. IV-B)
  EXPECT_EQ(warp.tau(), 0.0);
  double expected = 0.0;
  for (const double e : {0.0, 0.01, 0.05, 0.1, 0.5, 0.0}) {
    expected += std::max(0.2, 1.2 - 10.0 * e);
    ASSERT_EQ(warp.advance(e), Status::Ok);
    EXPECT_NEAR(warp.tau(), expected, 1e-12);
  }
  warp.reset();
  EXPECT_EQ(warp.tau(), 0.0);
}

TEST(TimeWarp, InvalidInputLeavesTauUnchanged) {
  TimeWarp warp;
  warp.advance(0.0);
  EXPECT_EQ(warp.advance(std::nan("")), Status::InvalidInput);
  EXPECT_EQ(warp.advance(-0.1), Status::InvalidInput);
  EXPECT_DOUBLE_EQ(warp.tau(), 1.2);
}

TEST(TimeWarp, RejectsBadParameters) {
  EXPECT_THROW(TimeWarp(0.0, 0.2, 10.0), ParameterError);
  EXPECT_THROW(TimeWarp(1.2, 0.0, 10.0), ParameterError);
  EXPECT_THROW(TimeWarp(1.2, 1.5, 10.0), ParameterError);
  EXPECT_THROW(TimeWarp(1.2, 0.2, -1.0), ParameterError);
  try {
    TimeWarp(1.2, 0.2, -1.0);
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "TimeWarp.p_tau must be >= 0, got -1");
  }
}
