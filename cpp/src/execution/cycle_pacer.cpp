#include "dlomimic/execution/cycle_pacer.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <thread>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic {

namespace {
constexpr std::size_t kBins = 100000;  // 1 us bins up to 100 ms
constexpr double kBinWidth = 1e-6;     // [s]
}  // namespace

CyclePacer::CyclePacer(double period, double max_overrun)
    : period_(period), max_overrun_(max_overrun), histogram_(kBins, 0) {
  require::positive("CyclePacer: period", period, " s");
  require::non_negative("CyclePacer: max_overrun", max_overrun, " s");
  period_ticks_ = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period));
  start();
}

void CyclePacer::start() {
  cycle_start_ = Clock::now();
  deadline_ = cycle_start_ + period_ticks_;
}

bool CyclePacer::finish_cycle() {
  const Clock::time_point now = Clock::now();
  const double work = std::chrono::duration<double>(now - cycle_start_).count();
  const double late = std::chrono::duration<double>(now - deadline_).count();
  ++timing_.cycles;
  timing_.max_cycle = std::max(timing_.max_cycle, work);
  const auto bin = static_cast<std::size_t>(std::max(0.0, work) / kBinWidth);
  ++histogram_[std::min(bin, kBins - 1)];
  timing_.last_overrun = 0.0;
  if (late > 0.0) {
    ++timing_.overruns;
    timing_.last_overrun = late;
    timing_.max_overrun = std::max(timing_.max_overrun, late);
    cycle_start_ = now;  // no catching up: the next cycle starts at once, one period to its deadline
    deadline_ = now + period_ticks_;
    return late <= max_overrun_;
  }
  std::this_thread::sleep_until(deadline_);
  cycle_start_ = deadline_;
  deadline_ += period_ticks_;
  return true;
}

CycleTiming CyclePacer::timing() const {
  CycleTiming t = timing_;
  if (t.cycles > 0) {
    // The smallest bin edge below which at least 99 % of the cycles lie.
    const auto rank = static_cast<std::int64_t>(std::ceil(0.99 * static_cast<double>(t.cycles)));
    std::int64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += histogram_[i];
      if (seen >= rank) {
        t.p99_cycle = std::min(static_cast<double>(i + 1) * kBinWidth, t.max_cycle);
        break;
      }
    }
  }
  return t;
}

}  // namespace dlomimic
