// dlomimic.sim.time_sim_robot (sim/sim_benchmark.hpp), used by `dlomimic bench sim`.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/sim/sim_benchmark.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_sim_benchmark(py::module_& m) {
  m.def(
      "time_sim_robot",
      [](sim::Simulator& simulator, int steps) {
        sim::SimTiming t;
        {
          py::gil_scoped_release release;
          t = sim::time_sim_robot(simulator, steps);
        }
        py::dict d;
        d["bare_step_us"] = t.bare_step_us;
        d["control_cycle_us"] = t.control_cycle_us;
        d["ik_us"] = t.ik_us;
        d["refresh_sense_us"] = t.refresh_sense_us;
        d["contacts"] = t.contacts;
        d["steps"] = t.steps;
        return d;
      },
      py::arg("simulator"), py::arg("steps") = 3000,
      "Median wall-clock costs [us] of a bare mj_step and of a SimRobot control cycle (C++ "
      "loops, interleaved blocks, GIL released); restores the simulator's state. Keys: "
      "bare_step_us, control_cycle_us, ik_us (one arm), refresh_sense_us, contacts, steps.");
}

}  // namespace dlomimic::bindings
