#pragma once
// Real-time pacing of a control loop to a clock (run_plan(realtime=True)): every cycle's work is
// followed by a sleep until its deadline, one period after the previous deadline. The timing
// statistics: cycles, deadline overruns (the work ended after the deadline), the longest and the
// 99th-percentile cycle time (work only, from the cycle's start to the end of its work).
//
// A cycle that overruns is not caught up: the next deadline is one period after the moment the late
// cycle ended (a burst of short cycles would jerk a real robot). An overrun longer than max_overrun
// fails the cycle: finish_cycle() returns false and the caller stops the robot.
//
// The clock is injected (PacerClock): the wall clock (SteadyPacerClock, the default) on a robot, a
// ManualPacerClock in tests, where time moves only when the test (the "work") advances it or the
// pacer sleeps, so that cycles, overruns and cycle times are exact.
//
// Times are integer nanoseconds. The p99 comes from a histogram of 1 us bins up to 100 ms (longer
// cycles count in the last bin): allocated once at construction; start(), finish_cycle() and the
// clocks' now_ns(), sleep_until_ns() never allocate and never throw.
#include <cstdint>
#include <vector>

namespace dlomimic {

//! The pacer's time source: a monotonic time [ns] and a sleep until a time on the same scale.
class PacerClock {
 public:
  virtual ~PacerClock() = default;
  virtual std::int64_t now_ns() noexcept = 0;                //!< monotonic [ns]
  virtual void sleep_until_ns(std::int64_t t_ns) noexcept = 0;  //!< returns at or after t_ns
};

//! The wall clock: std::chrono::steady_clock, and a real sleep of the calling thread.
class SteadyPacerClock final : public PacerClock {
 public:
  std::int64_t now_ns() noexcept override;
  void sleep_until_ns(std::int64_t t_ns) noexcept override;
  //! The one instance every pacer without a clock of its own uses (stateless).
  static SteadyPacerClock& instance() noexcept;
};

//! A fake clock: its time changes only by advance() (the work of a cycle, a hiccup) or by a
//! sleep, which jumps it to the wake-up time (a sleep into the past returns at once).
class ManualPacerClock final : public PacerClock {
 public:
  //! start [s]: finite, >= 0 and < 9e9 (the int64 nanoseconds); ParameterError otherwise.
  explicit ManualPacerClock(double start = 0.0);
  std::int64_t now_ns() noexcept override { return t_ns_; }
  void sleep_until_ns(std::int64_t t_ns) noexcept override;
  //! Moves the time forward by seconds (finite, >= 0 and < 9e9; ParameterError otherwise),
  //! rounded to 1 ns.
  void advance(double seconds);
  double now() const noexcept { return static_cast<double>(t_ns_) * 1e-9; }  //!< [s]
  std::int64_t sleeps() const noexcept { return sleeps_; }  //!< sleep_until_ns calls so far

 private:
  std::int64_t t_ns_;
  std::int64_t sleeps_ = 0;
};

//! Timing statistics of a paced loop.
struct CycleTiming {
  std::int64_t cycles = 0;     //!< paced cycles [-]
  std::int64_t overruns = 0;   //!< cycles whose work ended after their deadline [-]
  double max_cycle = 0.0;      //!< longest cycle (work) time [s]
  double p99_cycle = 0.0;      //!< 99th percentile of the cycle times [s] (1 us resolution)
  double max_overrun = 0.0;    //!< longest overrun past a deadline [s]
  double last_overrun = 0.0;   //!< overrun of the last cycle [s] (0 when on time)
};

class CyclePacer {
 public:
  //! period > 0 [s] (at least 1 ns, at most 1e6 s); max_overrun >= 0 [s]. ParameterError naming
  //! the value otherwise. `clock` must outlive the pacer.
  CyclePacer(double period, double max_overrun, PacerClock& clock = SteadyPacerClock::instance());

  //! (Re)starts the clock: the current cycle begins now, its deadline is one period ahead. Called
  //! before the first cycle and after every pause that is not a control cycle (the look of a grasp).
  void start() noexcept;
  //! Ends the current cycle's work: records its time, counts an overrun, sleeps until the deadline.
  //! Returns false if the work ended more than max_overrun after the deadline.
  bool finish_cycle() noexcept;

  //! The statistics so far (p99 computed from the histogram).
  CycleTiming timing() const;
  double period() const { return period_; }        //!< [s]
  double max_overrun() const { return max_overrun_; }  //!< [s]
  double last_overrun() const { return timing_.last_overrun; }  //!< of the last cycle [s]

 private:
  double period_;
  double max_overrun_;
  PacerClock* clock_;
  std::int64_t period_ns_;
  std::int64_t max_overrun_ns_;
  std::int64_t cycle_start_ns_ = 0;
  std::int64_t deadline_ns_ = 0;
  CycleTiming timing_;
  std::vector<std::int64_t> histogram_;  // cycles per 1 us bin of cycle time
};

}  // namespace dlomimic
