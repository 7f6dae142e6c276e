#include "dlomimic/execution/cycle_pacer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic {

namespace {
constexpr std::size_t kBins = 100000;  // 1 us bins up to 100 ms
constexpr std::int64_t kBinNs = 1000;  // bin width [ns]
constexpr double kNs = 1e-9;           // [s] per ns
constexpr double kMaxPeriod = 1e6;     // [s]
// Beyond this bound [s] an overrun cannot be reached (and the nanoseconds would not fit an int64).
constexpr double kUnboundedOverrun = 1e9;
using SteadyClock = std::chrono::steady_clock;
}  // namespace

std::int64_t SteadyPacerClock::now_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(SteadyClock::now().time_since_epoch()).count();
}

void SteadyPacerClock::sleep_until_ns(std::int64_t t_ns) noexcept {
  std::this_thread::sleep_until(SteadyClock::time_point(
      std::chrono::duration_cast<SteadyClock::duration>(std::chrono::nanoseconds(t_ns))));
}

SteadyPacerClock& SteadyPacerClock::instance() noexcept {
  static SteadyPacerClock clock;
  return clock;
}

namespace {
// [s] -> [ns] of a ManualPacerClock time: finite, >= 0, and within an int64 of nanoseconds.
std::int64_t manual_clock_ns(const char* what, double seconds) {
  require::that(std::isfinite(seconds) && seconds >= 0.0 && seconds < 9e9, what, seconds, "finite, >= 0 and < 9e9 s");
  return std::llround(seconds / kNs);
}
}  // namespace

ManualPacerClock::ManualPacerClock(double start) : t_ns_(manual_clock_ns("ManualPacerClock: start", start)) {}

void ManualPacerClock::sleep_until_ns(std::int64_t t_ns) noexcept {
  ++sleeps_;
  t_ns_ = std::max(t_ns_, t_ns);
}

void ManualPacerClock::advance(double seconds) {
  t_ns_ += manual_clock_ns("ManualPacerClock.advance: seconds", seconds);
}

CyclePacer::CyclePacer(double period, double max_overrun, PacerClock& clock)
    : period_(period), max_overrun_(max_overrun), clock_(&clock), histogram_(kBins, 0) {
  require::positive("CyclePacer: period", period, " s");
  require::that(period >= kNs && period <= kMaxPeriod, "CyclePacer: period", period, "in [1e-09, 1e+06] s");
  require::non_negative("CyclePacer: max_overrun", max_overrun, " s");
  period_ns_ = std::llround(period / kNs);
  max_overrun_ns_ = max_overrun >= kUnboundedOverrun ? std::numeric_limits<std::int64_t>::max()
                                                     : std::llround(max_overrun / kNs);
  start();
}

void CyclePacer::start() noexcept {
  cycle_start_ns_ = clock_->now_ns();
  deadline_ns_ = cycle_start_ns_ + period_ns_;
}

bool CyclePacer::finish_cycle() noexcept {
  const std::int64_t now = clock_->now_ns();
  const std::int64_t work_ns = std::max<std::int64_t>(0, now - cycle_start_ns_);
  const std::int64_t late_ns = now - deadline_ns_;
  const double work = static_cast<double>(work_ns) * kNs;
  ++timing_.cycles;
  timing_.max_cycle = std::max(timing_.max_cycle, work);
  ++histogram_[std::min(static_cast<std::size_t>(work_ns / kBinNs), kBins - 1)];
  timing_.last_overrun = 0.0;
  if (late_ns > 0) {
    const double late = static_cast<double>(late_ns) * kNs;
    ++timing_.overruns;
    timing_.last_overrun = late;
    timing_.max_overrun = std::max(timing_.max_overrun, late);
    cycle_start_ns_ = now;  // no catching up: the next cycle starts at once, one period to its deadline
    deadline_ns_ = now + period_ns_;
    return late_ns <= max_overrun_ns_;
  }
  clock_->sleep_until_ns(deadline_ns_);
  cycle_start_ns_ = deadline_ns_;
  deadline_ns_ += period_ns_;
  return true;
}

CycleTiming CyclePacer::timing() const {
  CycleTiming t = timing_;
  if (t.cycles > 0) {
    // The smallest bin edge below which at least 99 % of the cycles lie.
    const std::int64_t rank = (99 * t.cycles + 99) / 100;  // ceil(0.99 cycles), in integers
    std::int64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += histogram_[i];
      if (seen >= rank) {
        t.p99_cycle = std::min(static_cast<double>(static_cast<std::int64_t>(i + 1) * kBinNs) * kNs, t.max_cycle);
        break;
      }
    }
  }
  return t;
}

}  // namespace dlomimic
