"""How late a real-time cycle may be before the session ends (run_plan's `max_overrun`).

The policy (docs/robots.md, "Real time"):

- A robot in **lockstep** (`robot.lockstep` is True: the simulated robot, in process or behind
  `dlomimic robot serve`) advances only when it is stepped. A late cycle delays its world as much as
  its controller: nothing moved in between, so a pause of the machine (the scheduler, another
  process, a page fault) need not end its session. `max_overrun = math.inf`: every overrun is
  counted in `result.pacing`, none stops the robot.
- **Any other robot** moves on its own clock. A cycle that is late leaves the arm on its last
  command while the world and the controller's references move on; a real arm's controller rides
  through a few lost cycles, not tens. `DEFAULT_MAX_OVERRUN` (10 control periods at 1 kHz) ends the
  session with `robot_fault` beyond that. Such a robot needs a machine that keeps the loop on time:
  an RT kernel (PREEMPT_RT), the control thread on an isolated core at a real-time priority, memory
  locked, no other load on that core.
"""
from __future__ import annotations

import math

__all__ = ["DEFAULT_MAX_OVERRUN", "max_overrun_for"]

#: The bound on a deadline overrun of a robot that does not wait [s]: 10 control periods at 1 kHz.
DEFAULT_MAX_OVERRUN = 0.01


def max_overrun_for(robot) -> float:
    """run_plan's bound on a deadline overrun for `robot` [s]: math.inf in lockstep, else
    DEFAULT_MAX_OVERRUN."""
    return math.inf if bool(getattr(robot, "lockstep", False)) else DEFAULT_MAX_OVERRUN
