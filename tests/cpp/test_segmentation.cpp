#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dlomimic/error.hpp"
#include "dlomimic/planning/segmentation.hpp"

using namespace dlomimic;

namespace {

// A synthetic demonstration: grasp events per arm and, before each close, an approach motion of
// the arm (0.1 m/s along x) from close - 4 s to close - 1 s, then 1 s still before the close;
// after each release a retract motion from open + 1 s to open + 3 s.
struct Synthetic {
  Eigen::VectorXd t, y_left, y_right;
  PositionSeries pos_left, pos_right;
};

struct GraspEvent {
  int arm;      // 0 left, 1 right
  bool close;   // grasp or release
  double time;  // [s]
};

Synthetic make_demo(const std::vector<GraspEvent>& events, double duration, double dt = 1e-3) {
  const auto n = static_cast<Eigen::Index>(std::llround(duration / dt)) + 1;
  Synthetic d;
  d.t = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) * dt);
  d.y_left = Eigen::VectorXd::Zero(n);
  d.y_right = Eigen::VectorXd::Zero(n);
  PositionSeries* pos[2] = {&d.pos_left, &d.pos_right};
  Eigen::VectorXd* y[2] = {&d.y_left, &d.y_right};
  for (int arm = 0; arm < 2; ++arm) {
    Eigen::VectorXd speed = Eigen::VectorXd::Zero(n);
    bool held = false;
    double since = 0.0;
    for (const GraspEvent& e : events) {
      if (e.arm != arm) continue;
      if (e.close) {
        for (Eigen::Index k = 0; k < n; ++k)
          if (d.t[k] >= e.time - 4.0 && d.t[k] < e.time - 1.0) speed[k] = 0.1;
        since = e.time;
      } else {
        for (Eigen::Index k = 0; k < n; ++k) {
          if (d.t[k] >= since && d.t[k] < e.time) (*y[arm])[k] = 0.3 + 0.4 * arm;
          if (d.t[k] >= e.time + 1.0 && d.t[k] < e.time + 3.0) speed[k] = 0.1;
        }
      }
      held = e.close;
    }
    if (held) {
      for (Eigen::Index k = 0; k < n; ++k)
        if (d.t[k] >= since) (*y[arm])[k] = 0.3 + 0.4 * arm;
    }
    pos[arm]->setZero(n, 3);
    for (Eigen::Index k = 1; k < n; ++k) {
      (*pos[arm])(k, 0) = (*pos[arm])(k - 1, 0) + speed[k - 1] * dt;
      (*pos[arm])(k, 1) = 0.5 * arm;
    }
  }
  return d;
}

// The paper's grasp sequence (Sec. IV-C, Fig. 6), timed like a 121 s demonstration.
std::vector<GraspEvent> paper_events() {
  return {{0, true, 10.0},  {1, true, 20.0},  {0, false, 30.0}, {1, false, 45.0},
          {1, true, 55.0},  {0, true, 65.0},  {1, false, 72.0}, {1, true, 80.0},
          {0, false, 88.0}, {1, false, 105.0}};
}

std::vector<Segment> run(const Synthetic& d, const SegmentationParams& p = {}) {
  return segment(d.t, d.y_left, d.y_right, d.pos_left, d.pos_right, p);
}

std::string states(const std::vector<Segment>& segments) {
  std::string out;
  for (const Segment& s : segments) {
    if (!out.empty()) out += ", ";
    out += state_name(s.left, s.right);
  }
  return out;
}

std::string error_of(const Synthetic& d) {
  try {
    run(d);
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Segmentation, ReproducesThePapersSequence) {
  const auto segments = run(make_demo(paper_events(), 121.0));
  EXPECT_EQ(states(segments),
            "I_l I_r, G_l I_r, S_l G_r, I_l M_r, I_l I_r, I_l G_r, G_l S_r, S_l G_r, I_l M_r, "
            "I_l I_r");
  // Boundaries: the approach starts 4 s before each close of a no-hold interval, the other
  // boundaries are grasp events.
  const std::vector<double> starts = {0, 6, 10, 30, 45, 51, 55, 72, 88, 105};
  ASSERT_EQ(segments.size(), starts.size());
  for (std::size_t i = 0; i < starts.size(); ++i) {
    EXPECT_NEAR(segments[i].start, starts[i], 1.5e-3) << i;
    if (i > 0) {
      EXPECT_EQ(segments[i].start, segments[i - 1].end) << i;
    }
  }
  EXPECT_EQ(segments.front().start, 0.0);
  EXPECT_NEAR(segments.back().end, 121.0, 1e-9);
}

TEST(Segmentation, ChatterShorterThanMinDurationChangesNothing) {
  Synthetic clean = make_demo(paper_events(), 121.0);
  Synthetic noisy = clean;
  // Gripper chatter: 50 ms flips right after each close and in the middle of holding phases,
  // and short dropouts of y while holding; a 100 ms pause in an approach motion.
  for (Eigen::Index k = 0; k < noisy.t.size(); ++k) {
    const double t = noisy.t[k];
    for (double c : {10.0, 20.0, 65.0}) {
      if (t >= c - 0.12 && t < c - 0.07) noisy.y_left[k] = noisy.y_right[k] = 0.5;
    }
    if (t >= 15.0 && t < 15.05) noisy.y_left[k] = 0.0;
    if (t >= 40.0 && t < 40.03) noisy.y_right[k] = 0.0;
    if (t >= 47.0 && t < 47.08) noisy.y_right[k] = 0.2;
    if (t >= 120.95) noisy.y_left[k] = 0.1;  // a flip at the very end
  }
  for (Eigen::Index k = 1; k < noisy.t.size(); ++k) {
    if (noisy.t[k] > 8.0 && noisy.t[k] <= 8.1) {
      noisy.pos_left.row(k) = noisy.pos_left.row(k - 1);  // pause in the left approach
    } else if (noisy.t[k] > 8.1) {
      noisy.pos_left(k, 0) = noisy.pos_left(k - 1, 0) + (clean.pos_left(k, 0) - clean.pos_left(k - 1, 0));
    }
  }
  const auto a = run(clean);
  const auto b = run(noisy);
  ASSERT_EQ(states(a), states(b));
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].start, b[i].start) << i;
    EXPECT_EQ(a[i].end, b[i].end) << i;
  }
}

TEST(Segmentation, ZeroMinDurationDisablesDebouncing) {
  Synthetic d = make_demo(paper_events(), 121.0);
  for (Eigen::Index k = 0; k < d.t.size(); ++k)
    if (d.t[k] >= 15.0 && d.t[k] < 15.05) d.y_left[k] = 0.0;  // left drops the tube for 50 ms
  SegmentationParams p;
  p.min_duration = 0.0;
  // With no debouncing the dropout is a release and a re-grasp by the left arm: holding alone
  // with a release next, the left manipulated (M) from 10 s to 15 s; not holding with its own close
  // next and no motion, it grasps (G) for the 50 ms; then the hand-over to the right as before.
  const auto segments = run(d, p);
  EXPECT_EQ(states(segments).substr(0, 48), "I_l I_r, G_l I_r, M_l I_r, G_l I_r, S_l G_r, I_l");
  ASSERT_GE(segments.size(), 5u);
  EXPECT_NEAR(segments[2].start, 10.0, 1e-9);
  EXPECT_NEAR(segments[3].start, 15.0, 1e-9);
  EXPECT_NEAR(segments[4].start, 15.05, 1e-9);
}

TEST(Segmentation, BothArmsManipulatingAtOnceIsAnErrorNamingTheTime) {
  // Both arms hold from 12 s and release within 50 ms of each other at 20 s: the tube was carried
  // with both arms, which the state machine does not admit.
  const Synthetic d =
      make_demo({{0, true, 10.0}, {1, true, 12.0}, {0, false, 20.0}, {1, false, 20.05}}, 30.0);
  EXPECT_EQ(error_of(d),
            "inadmissible demonstration: transition (S_l G_r) -> (I_l I_r) at t = 20.050 s (one "
            "arm at a time grasps or manipulates; see docs/plan_extraction.md for the admissible "
            "transitions)");
}

TEST(Segmentation, BothArmsHoldingAtTheStartIsAnError) {
  const Synthetic d = make_demo({{0, true, -1.0}, {1, true, -1.0}, {0, false, 5.0}}, 10.0);
  EXPECT_NE(error_of(d).find("both arms hold the tube at t = 0.000 s"), std::string::npos)
      << error_of(d);
}

TEST(Segmentation, StartingWithOneArmHoldingIsManipulation) {
  const auto segments = run(make_demo({{1, true, -1.0}, {1, false, 5.0}}, 10.0));
  EXPECT_EQ(states(segments), "I_l M_r, I_l I_r");
  EXPECT_NEAR(segments[0].end, 5.0, 1e-9);
}

TEST(Segmentation, InputsAreValidated) {
  const Synthetic good = make_demo(paper_events(), 20.0);
  auto message = [&](auto mutate) {
    Synthetic d = good;
    mutate(d);
    try {
      run(d);
    } catch (const ParameterError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message([](Synthetic& d) { d.y_right.conservativeResize(d.y_right.size() - 1); }),
            "y_right has 20000 samples but t has 20001");
  EXPECT_EQ(message([](Synthetic& d) { d.t[7] = d.t[6]; }),
            "t[7] = 0.0060000000000000001 is not greater than t[6] = 0.0060000000000000001: time "
            "must be strictly increasing");
  EXPECT_EQ(message([](Synthetic& d) { d.pos_right(12, 2) = NAN; }),
            "pos_right[12, 2] = nan: positions must be finite");
  EXPECT_EQ(message([](Synthetic& d) { d.y_left[3] = -0.1; }),
            "y_left[3] = -0.10000000000000001: a grasp point must be a finite arc length >= 0 (0 = "
            "not grasped)");
  EXPECT_EQ(message([](Synthetic& d) { d.t[4] = INFINITY; }), "t[4] = inf: time must be finite");
  EXPECT_EQ(message([](Synthetic& d) { d.pos_left.conservativeResize(5, 3); }),
            "pos_left has 5 samples but t has 20001");
}

TEST(Segmentation, ParamsAreValidated) {
  SegmentationParams p;
  p.speed_threshold = 0.0;
  EXPECT_THROW(p.validate(), ParameterError);
  p = SegmentationParams{};
  p.min_duration = -1.0;
  try {
    p.validate();
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "SegmentationParams.min_duration must be finite and >= 0 [s], got -1");
  }
  EXPECT_NO_THROW(SegmentationParams{}.validate());
}

TEST(Segmentation, StateMachineNeverHasTwoActiveArms) {
  const Primitive all[] = {Primitive::Grasp, Primitive::Support, Primitive::Manipulate,
                           Primitive::Idle};
  int states = 0;
  for (Primitive l : all) {
    for (Primitive r : all) {
      if (!is_admissible_state(l, r)) continue;
      ++states;
      const bool l_active = l == Primitive::Grasp || l == Primitive::Manipulate;
      const bool r_active = r == Primitive::Grasp || r == Primitive::Manipulate;
      EXPECT_FALSE(l_active && r_active) << state_name(l, r);
      // Every transition leads into an admissible state and changes the state.
      for (Primitive l2 : all)
        for (Primitive r2 : all)
          if (is_admissible_transition(l, r, l2, r2)) {
            EXPECT_TRUE(is_admissible_state(l2, r2));
            EXPECT_FALSE(l == l2 && r == r2);
          }
    }
  }
  EXPECT_EQ(states, 7);
  EXPECT_EQ(admissible_transitions().size(), 18u);
}

TEST(Segmentation, PrimitiveLetters) {
  EXPECT_EQ(to_letter(primitive_from_letter("M")), 'M');
  EXPECT_THROW(primitive_from_letter("X"), ParameterError);
}
