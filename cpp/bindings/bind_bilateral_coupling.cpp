#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/teleop/bilateral_coupling.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_bilateral_coupling(py::module_& m) {
  using P = BilateralCouplingParams;
  py::class_<P>(m, "BilateralCouplingParams",
                "Parameters of the bilateral teleoperation coupling (SI units, isotropic).")
      .def(py::init([](py::kwargs kwargs) {
             P p;
             for (auto item : kwargs) {
               const std::string key = py::str(item.first);
               const double v = item.second.cast<double>();
               if (key == "mass") p.mass = v;
               else if (key == "damping") p.damping = v;
               else if (key == "inertia") p.inertia = v;
               else if (key == "rotational_damping") p.rotational_damping = v;
               else if (key == "slave_mass") p.slave_mass = v;
               else if (key == "slave_damping") p.slave_damping = v;
               else if (key == "slave_stiffness") p.slave_stiffness = v;
               else if (key == "slave_inertia") p.slave_inertia = v;
               else if (key == "slave_rotational_damping") p.slave_rotational_damping = v;
               else if (key == "slave_rotational_stiffness") p.slave_rotational_stiffness = v;
               else
                 throw ParameterError("BilateralCouplingParams: unknown field '" + key + "'");
             }
             p.validate();
             return p;
           }),
           "Keywords: mass [kg], damping [Ns/m], inertia [Nms^2/rad], rotational_damping "
           "[Nms/rad] (virtual admittance); slave_mass, slave_damping, slave_stiffness [N/m], "
           "slave_inertia, slave_rotational_damping, slave_rotational_stiffness [Nm/rad] (slave "
           "impedance). Defaults in bilateral_coupling.hpp.")
      .def_readonly("mass", &P::mass)
      .def_readonly("damping", &P::damping)
      .def_readonly("inertia", &P::inertia)
      .def_readonly("rotational_damping", &P::rotational_damping)
      .def_readonly("slave_mass", &P::slave_mass)
      .def_readonly("slave_damping", &P::slave_damping)
      .def_readonly("slave_stiffness", &P::slave_stiffness)
      .def_readonly("slave_inertia", &P::slave_inertia)
      .def_readonly("slave_rotational_damping", &P::slave_rotational_damping)
      .def_readonly("slave_rotational_stiffness", &P::slave_rotational_stiffness);

  py::class_<BilateralCoupling>(
      m, "BilateralCoupling",
      "One virtual admittance M_v a + D_v v = f_master + f_slave; the master tracks it, the slave "
      "tracks it through the impedance M_s e'' + D_s e' + K_s e = f_slave.")
      .def(py::init<const P&>(), py::arg("params") = P())
      .def(
          "reset",
          [](BilateralCoupling& self, const Array& pose) {
            if (self.reset(vector_arg<7>(pose, "BilateralCoupling.reset", "pose")) != Status::Ok) {
              throw_invalid_sample("BilateralCoupling.reset", "pose", pose);
            }
          },
          py::arg("pose"), "Everything at pose (7,) [x y z qw qx qy qz], at rest.")
      .def(
          "step",
          [](BilateralCoupling& self, const Array& f_master, const Array& f_slave, double dt) {
            const char* where = "BilateralCoupling.step";
            if (self.step(vector_arg<6>(f_master, where, "f_master"),
                          vector_arg<6>(f_slave, where, "f_slave"), dt) != Status::Ok) {
              const std::string fault = self.fault();
              throw_invalid_sample(where, fault,
                                   fault == "f_master"  ? py::object(f_master)
                                   : fault == "f_slave" ? py::object(f_slave)
                                                        : py::object(py::float_(dt)));
            }
            return self.slave_command();
          },
          py::arg("f_master"), py::arg("f_slave"), py::arg("dt"),
          "One period dt [s]: hand wrench on the master (6,), measured slave wrench (6,) [N, Nm] "
          "-> slave pose command (7,).")
      .def_property_readonly("master_pose", [](const BilateralCoupling& s) { return s.state().master_pose; },
                             "(7,) master handle = virtual admittance pose")
      .def_property_readonly("master_twist", [](const BilateralCoupling& s) { return s.state().master_twist; },
                             "(6,) [m/s, rad/s]")
      .def_property_readonly("slave_command", [](const BilateralCoupling& s) { return s.state().slave_command; },
                             "(7,) slave pose command")
      .def_property_readonly("slave_offset", [](const BilateralCoupling& s) { return s.state().slave_offset; },
                             "(6,) [e, e_r] of the slave command from the virtual admittance [m, rad]")
      .def_property_readonly("feedback", [](const BilateralCoupling& s) { return s.state().feedback; },
                             "(6,) wrench the master device applies to the hand [N, Nm]")
      .def_property_readonly("params", &BilateralCoupling::params);
}

}  // namespace dlomimic::bindings
