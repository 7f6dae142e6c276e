#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/error.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

py::handle passivity_warning_type() {
  static py::object type = py::reinterpret_steal<py::object>(
      PyErr_NewException("dlomimic.core.PassivityWarning", PyExc_UserWarning, nullptr));
  return type;
}

void bind_error(py::module_& m) {
  // Python bases are tuples so that e.g. ParameterError is both a dlomimic.Error and a ValueError.
  static py::exception<Error> error(m, "Error", PyExc_Exception);
  const auto derive = [&m](const char* name, PyObject* builtin) {
    return py::reinterpret_steal<py::object>(
        PyErr_NewException((std::string("dlomimic.") + name).c_str(),
                           py::make_tuple(error, py::handle(builtin)).ptr(), nullptr));
  };
  static py::object parameter_error = derive("ParameterError", PyExc_ValueError);
  static py::object invalid_sample = derive("InvalidSample", PyExc_ValueError);
  static py::object safety_error = derive("SafetyError", PyExc_RuntimeError);
  static py::object simulation_error = derive("SimulationError", PyExc_RuntimeError);
  static py::object robot_error = derive("RobotError", PyExc_RuntimeError);
  m.attr("ParameterError") = parameter_error;
  m.attr("InvalidSample") = invalid_sample;
  m.attr("SafetyError") = safety_error;
  m.attr("SimulationError") = simulation_error;
  m.attr("RobotError") = robot_error;
  // A warning, not an error: the gains are valid, only their passivity is not guaranteed.
  m.attr("PassivityWarning") = passivity_warning_type();
  error.attr("__module__") = "dlomimic";

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParameterError& e) {
      PyErr_SetString(parameter_error.ptr(), e.what());
    } catch (const InvalidSample& e) {
      PyErr_SetString(invalid_sample.ptr(), e.what());
    } catch (const SafetyError& e) {
      PyErr_SetString(safety_error.ptr(), e.what());
    } catch (const SimulationError& e) {
      PyErr_SetString(simulation_error.ptr(), e.what());
    } catch (const RobotError& e) {
      PyErr_SetString(robot_error.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  py::enum_<Status>(m, "Status", "Result of a per-cycle call.")
      .value("Ok", Status::Ok)
      .value("InvalidInput", Status::InvalidInput)
      .value("Finished", Status::Finished)
      .value("SafetyStop", Status::SafetyStop)
      .value("PhysicsError", Status::PhysicsError);
}

}  // namespace dlomimic::bindings
