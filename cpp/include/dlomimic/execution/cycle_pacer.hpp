#pragma once
// Real-time pacing of a control loop to the wall clock (run_plan(realtime=True)): every cycle's work
// is followed by a sleep until its deadline, one period after the previous deadline. The timing
// statistics: cycles, deadline overruns (the work ended after the deadline), the longest and the
// 99th-percentile cycle time (work only, from the cycle's start to the end of its work).
//
// A cycle that overruns is not caught up: the next deadline is one period after the moment the late
// cycle ended (a burst of short cycles would jerk a real robot). An overrun longer than max_overrun
// fails the cycle: finish_cycle() returns false and the caller stops the robot.
//
// The p99 comes from a histogram of 1 us bins up to 100 ms (longer cycles count in the last bin):
// allocated once at construction; start(), finish_cycle() never allocate and never throw.
#include <chrono>
#include <cstdint>
#include <vector>

namespace dlomimic {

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
  using Clock = std::chrono::steady_clock;

  //! period > 0 [s]; max_overrun >= 0 [s]. ParameterError naming the value otherwise.
  CyclePacer(double period, double max_overrun);

  //! (Re)starts the clock: the current cycle begins now, its deadline is one period ahead. Called
  //! before the first cycle and after every pause that is not a control cycle (the look of a grasp).
  void start();
  //! Ends the current cycle's work: records its time, counts an overrun, sleeps until the deadline.
  //! Returns false if the work ended more than max_overrun after the deadline.
  bool finish_cycle();

  //! The statistics so far (p99 computed from the histogram).
  CycleTiming timing() const;
  double period() const { return period_; }        //!< [s]
  double max_overrun() const { return max_overrun_; }  //!< [s]
  double last_overrun() const { return timing_.last_overrun; }  //!< of the last cycle [s]

 private:
  double period_;
  double max_overrun_;
  Clock::duration period_ticks_;
  Clock::time_point cycle_start_;
  Clock::time_point deadline_;
  CycleTiming timing_;
  std::vector<std::int64_t> histogram_;  // cycles per 1 us bin of cycle time
};

}  // namespace dlomimic
