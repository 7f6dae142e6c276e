#include "dlomimic/planning/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic {

namespace {

constexpr Primitive G = Primitive::Grasp;
constexpr Primitive S = Primitive::Support;
constexpr Primitive M = Primitive::Manipulate;
constexpr Primitive I = Primitive::Idle;

struct Edge {
  Primitive left_from, right_from, left_to, right_to;
};

// The combined state machine (see the header and docs/plan_extraction.md for why these edges).
constexpr Edge kEdges[] = {
    {I, I, G, I}, {I, I, I, G},                //
    {G, I, S, G}, {G, I, M, I},                //
    {I, G, G, S}, {I, G, I, M},                //
    {S, G, I, M}, {S, G, G, S}, {S, G, M, I},  //
    {G, S, M, I}, {G, S, S, G}, {G, S, I, M},  //
    {M, I, I, I}, {M, I, G, I}, {M, I, I, G},  //
    {I, M, I, I}, {I, M, G, I}, {I, M, I, G},  //
};

std::string format_time(double t) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "t = %.3f s", t);
  return buffer;
}

std::string format_value(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

void check_series(const char* name, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Index n) {
  if (y.size() != n) {
    throw ParameterError(std::string(name) + " has " + std::to_string(y.size()) +
                         " samples but t has " + std::to_string(n));
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!std::isfinite(y[k]) || y[k] < 0.0) {
      throw ParameterError(std::string(name) + "[" + std::to_string(k) + "] = " +
                           format_value(y[k]) +
                           ": a grasp point must be a finite arc length >= 0 (0 = not grasped)");
    }
  }
}

void check_positions(const char* name, const Eigen::Ref<const PositionSeries>& p, Eigen::Index n) {
  if (p.rows() != n) {
    throw ParameterError(std::string(name) + " has " + std::to_string(p.rows()) +
                         " samples but t has " + std::to_string(n));
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(p(k, c))) {
        throw ParameterError(std::string(name) + "[" + std::to_string(k) + ", " +
                             std::to_string(c) + "] = " + format_value(p(k, c)) +
                             ": positions must be finite");
      }
    }
  }
}

// Debounces a boolean series x[0..n) sampled at t[0..n) in place: a run of equal values shorter
// than min_duration takes the value of the last accepted run (of the first accepted run, before
// any). A run's duration is the time from its first sample to the first sample of the next run
// (to t[n-1] for the last run).
void debounce(const double* t, std::uint8_t* x, std::size_t n, double min_duration) {
  if (n == 0 || min_duration <= 0.0) return;
  const auto run_end = [&](std::size_t begin) {
    std::size_t end = begin + 1;
    while (end < n && x[end] == x[begin]) ++end;
    return end;
  };
  const auto duration = [&](std::size_t begin, std::size_t end) {
    return t[std::min(end, n - 1)] - t[begin];
  };
  std::uint8_t stable = x[0];
  for (std::size_t begin = 0; begin < n;) {
    const std::size_t end = run_end(begin);
    if (duration(begin, end) >= min_duration) {
      stable = x[begin];
      break;
    }
    begin = end;
  }
  for (std::size_t begin = 0; begin < n;) {
    const std::size_t end = run_end(begin);
    if (duration(begin, end) >= min_duration) {
      stable = x[begin];
    } else {
      std::fill(x + begin, x + end, stable);
    }
    begin = end;
  }
}

// moving[k]: the forward-difference speed over [t_k, t_k+1] reaches the threshold (the last
// sample repeats the previous one). Debounced per interval by the caller.
std::vector<std::uint8_t> moving_series(const Eigen::Ref<const Eigen::VectorXd>& t,
                                        const Eigen::Ref<const PositionSeries>& p,
                                        const SegmentationParams& params) {
  const Eigen::Index n = t.size();
  std::vector<std::uint8_t> moving(static_cast<std::size_t>(n), 0);
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    const double dx = p(k + 1, 0) - p(k, 0);
    const double dy = p(k + 1, 1) - p(k, 1);
    const double dz = p(k + 1, 2) - p(k, 2);
    const double reach = params.speed_threshold * (t[k + 1] - t[k]);
    moving[static_cast<std::size_t>(k)] = (dx * dx + dy * dy + dz * dz) >= reach * reach;
  }
  moving[static_cast<std::size_t>(n - 1)] = moving[static_cast<std::size_t>(n - 2)];
  return moving;
}

struct Event {
  std::size_t index;  // first sample of the new (debounced) holding state
  int arm;            // 0 = left, 1 = right
  bool close;         // true: grasp (0 -> held), false: release
};

// A piece of constant combined state over samples [begin, end).
struct Piece {
  std::size_t begin, end;
  Primitive left, right;
};

}  // namespace

char to_letter(Primitive primitive) {
  switch (primitive) {
    case Primitive::Grasp: return 'G';
    case Primitive::Support: return 'S';
    case Primitive::Manipulate: return 'M';
    case Primitive::Idle: return 'I';
  }
  return '?';
}

Primitive primitive_from_letter(const std::string& letter) {
  if (letter == "G") return Primitive::Grasp;
  if (letter == "S") return Primitive::Support;
  if (letter == "M") return Primitive::Manipulate;
  if (letter == "I") return Primitive::Idle;
  throw ParameterError("unknown primitive '" + letter + "': expected one of G, S, M, I");
}

std::string state_name(Primitive left, Primitive right) {
  return std::string(1, to_letter(left)) + "_l " + std::string(1, to_letter(right)) + "_r";
}

void SegmentationParams::validate() const {
  require::non_negative("SegmentationParams.min_duration", min_duration, " [s]");
  require::positive("SegmentationParams.speed_threshold", speed_threshold, " [m/s]");
}

bool is_admissible_state(Primitive left, Primitive right) {
  for (const Edge& e : kEdges) {
    if (e.left_from == left && e.right_from == right) return true;
  }
  return false;
}

bool is_admissible_transition(Primitive left_from, Primitive right_from, Primitive left_to,
                              Primitive right_to) {
  for (const Edge& e : kEdges) {
    if (e.left_from == left_from && e.right_from == right_from && e.left_to == left_to &&
        e.right_to == right_to) {
      return true;
    }
  }
  return false;
}

std::vector<std::pair<std::string, std::string>> admissible_transitions() {
  std::vector<std::pair<std::string, std::string>> edges;
  for (const Edge& e : kEdges) {
    edges.emplace_back(std::string{to_letter(e.left_from), to_letter(e.right_from)},
                       std::string{to_letter(e.left_to), to_letter(e.right_to)});
  }
  return edges;
}

std::vector<Segment> segment(const Eigen::Ref<const Eigen::VectorXd>& t,
                             const Eigen::Ref<const Eigen::VectorXd>& y_left,
                             const Eigen::Ref<const Eigen::VectorXd>& y_right,
                             const Eigen::Ref<const PositionSeries>& pos_left,
                             const Eigen::Ref<const PositionSeries>& pos_right,
                             const SegmentationParams& params) {
  params.validate();
  const Eigen::Index n = t.size();
  if (n < 2) {
    throw ParameterError("t must have at least 2 samples, got " + std::to_string(n));
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!std::isfinite(t[k])) {
      throw ParameterError("t[" + std::to_string(k) + "] = " + format_value(t[k]) +
                           ": time must be finite");
    }
    if (k > 0 && !(t[k] > t[k - 1])) {
      throw ParameterError("t[" + std::to_string(k) + "] = " + format_value(t[k]) +
                           " is not greater than t[" + std::to_string(k - 1) + "] = " +
                           format_value(t[k - 1]) + ": time must be strictly increasing");
    }
  }
  check_series("y_left", y_left, n);
  check_series("y_right", y_right, n);
  check_positions("pos_left", pos_left, n);
  check_positions("pos_right", pos_right, n);

  const std::size_t count = static_cast<std::size_t>(n);
  // 1. Debounced holding series per arm.
  std::vector<std::uint8_t> held[2] = {std::vector<std::uint8_t>(count),
                                       std::vector<std::uint8_t>(count)};
  for (Eigen::Index k = 0; k < n; ++k) {
    held[0][static_cast<std::size_t>(k)] = y_left[k] != 0.0;
    held[1][static_cast<std::size_t>(k)] = y_right[k] != 0.0;
  }
  debounce(t.data(), held[0].data(), count, params.min_duration);
  debounce(t.data(), held[1].data(), count, params.min_duration);
  std::vector<std::uint8_t> moving[2] = {moving_series(t, pos_left, params),
                                         moving_series(t, pos_right, params)};

  // 2. Events of both arms in time order (left first at equal samples).
  std::vector<Event> events;
  for (std::size_t k = 1; k < count; ++k) {
    for (int arm = 0; arm < 2; ++arm) {
      if (held[arm][k] != held[arm][k - 1]) events.push_back({k, arm, held[arm][k] != 0});
    }
  }

  // Start of the G piece of `arm` closing at sample `close` in an interval starting at `begin`:
  // the first sample of its last continuous motion before the close; the interval's start if the
  // motion began earlier or if the arm did not move at all (the whole interval is then the grasp).
  // The motion series is debounced within [begin, close) only, so that a motion continuing
  // through the close or a short pause in the approach does not move the start.
  const auto grasp_start = [&](int arm, std::size_t begin, std::size_t close) {
    std::uint8_t* mv = moving[arm].data();
    debounce(t.data() + begin, mv + begin, close - begin, params.min_duration);
    std::size_t k = close;
    while (k > begin && !mv[k - 1]) --k;  // the still phase right before the close
    if (k == begin) return begin;         // no motion in the interval
    while (k > begin && mv[k - 1]) --k;   // the motion itself
    return k;
  };

  std::vector<Piece> pieces;
  bool hold[2] = {held[0][0] != 0, held[1][0] != 0};
  bool have_previous = false;
  Primitive previous[2] = {I, I};
  std::size_t begin = 0;
  for (std::size_t e = 0; e <= events.size(); ++e) {
    const bool last = e == events.size();
    const std::size_t end = last ? count - 1 : events[e].index;
    const Event* next = last ? nullptr : &events[e];
    Primitive state[2] = {I, I};
    std::size_t grasp_begin = begin;  // where a G piece starts inside a no-hold interval
    int grasping_arm = -1;
    if (!hold[0] && !hold[1]) {
      if (next != nullptr && next->close) {
        grasping_arm = next->arm;
        grasp_begin = grasp_start(next->arm, begin, end);
      }
    } else if (hold[0] != hold[1]) {
      const int a = hold[0] ? 0 : 1;
      if (next != nullptr && next->arm != a && next->close) {
        state[a] = S;
        state[1 - a] = G;
      } else {
        state[a] = M;
      }
    } else {
      if (!have_previous) {
        throw ParameterError(
            "inadmissible demonstration: both arms hold the tube at " + format_time(t[0]) +
            ", the start, so the hand-over state is unknown (start with at most one arm holding)");
      }
      state[0] = previous[0];
      state[1] = previous[1];
    }
    if (grasping_arm >= 0) {
      if (grasp_begin > begin) pieces.push_back({begin, grasp_begin, I, I});
      Primitive g[2] = {I, I};
      g[grasping_arm] = G;
      pieces.push_back({grasp_begin, end, g[0], g[1]});
      previous[0] = g[0];
      previous[1] = g[1];
    } else {
      pieces.push_back({begin, end, state[0], state[1]});
      previous[0] = state[0];
      previous[1] = state[1];
    }
    have_previous = true;
    if (!last) hold[next->arm] = next->close;
    begin = end;
  }

  // 3. Merge equal consecutive states and drop empty pieces, then fold short segments into the
  // previous segment (the first ones into the next), merging again.
  std::vector<Segment> merged;
  for (const Piece& p : pieces) {
    if (p.end <= p.begin) continue;
    const double start = t[static_cast<Eigen::Index>(p.begin)];
    const double stop = t[static_cast<Eigen::Index>(p.end)];
    if (!merged.empty() && merged.back().left == p.left && merged.back().right == p.right) {
      merged.back().end = stop;
    } else {
      merged.push_back({start, stop, p.left, p.right});
    }
  }
  std::vector<Segment> folded;
  folded.reserve(merged.size());
  bool pending = false;
  double pending_start = 0.0;
  for (std::size_t i = 0; i < merged.size(); ++i) {
    Segment s = merged[i];
    if (pending) s.start = pending_start;
    const bool short_one = s.end - s.start < params.min_duration;
    if (short_one && !folded.empty()) {
      folded.back().end = s.end;
      pending = false;
      continue;
    }
    if (short_one && i + 1 < merged.size()) {
      pending = true;
      pending_start = s.start;
      continue;
    }
    pending = false;
    if (!folded.empty() && folded.back().left == s.left && folded.back().right == s.right) {
      folded.back().end = s.end;
    } else {
      folded.push_back(s);
    }
  }

  // Validation against the state machine.
  for (std::size_t i = 0; i < folded.size(); ++i) {
    const Segment& s = folded[i];
    if (!is_admissible_state(s.left, s.right)) {
      throw ParameterError("inadmissible demonstration: state (" + state_name(s.left, s.right) +
                           ") at " + format_time(s.start) +
                           " (one arm at a time grasps or manipulates)");
    }
    if (i > 0) {
      const Segment& p = folded[i - 1];
      if (!is_admissible_transition(p.left, p.right, s.left, s.right)) {
        throw ParameterError("inadmissible demonstration: transition (" +
                             state_name(p.left, p.right) + ") -> (" +
                             state_name(s.left, s.right) + ") at " + format_time(s.start) +
                             " (one arm at a time grasps or manipulates; see "
                             "docs/plan_extraction.md for the admissible transitions)");
      }
    }
  }
  return folded;
}

}  // namespace dlomimic
