#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <iterator>
#include <optional>
#include <sstream>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/control/admittance_params.hpp"
#include "dlomimic/control/passivity.hpp"
#include "dlomimic/robot/safety.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

namespace {

// PassivityWarning when the paper's law (passivity "off") is not passive at speeds the safety
// layer allows (docs/control.md).
void warn_unless_passive(const AdmittanceParams& params) {
  if (params.passivity != PassivityMode::Off) return;
  const double bound = passivity_bound(params);
  const double limit = SafetyLimits().linear_speed;
  if (bound >= limit) return;
  std::ostringstream message;
  message << "AdmittanceParams: with p_m = " << params.p_m << " kg/m and d_min = " << params.d_min
          << " Ns/m eqs. (1)-(3) are passive only below " << bound
          << " m/s, under the safety layer's linear_speed " << limit
          << " m/s; use passivity='tank' (docs/control.md)";
  if (PyErr_WarnEx(passivity_warning_type().ptr(), message.str().c_str(), 2) < 0) {
    throw py::error_already_set();
  }
}

// The keyword constructor's arguments in its order, each a read-only field of the same name:
// AdmittanceParams.fields() (the field lists of the Python side are derived from it;
// tests/python/test_admittance_params.py checks it against the constructor's signature).
constexpr const char* kFields[] = {"m", "d", "k", "p_m", "p_d", "p_k", "k_min", "d_min", "M_o", "D_o",
                                   "K_o", "form", "passivity", "tank_initial", "tank_max", "tank_min",
                                   "tank_share"};

}  // namespace

void bind_admittance_params(py::module_& m) {
  const Vector3 M_o = Vector3::Constant(paper::kRotationalInertia);
  const Vector3 D_o = Vector3::Constant(paper::kRotationalDamping);
  const Vector3 K_o = Vector3::Constant(paper::kRotationalStiffness);
  py::class_<AdmittanceParams>(m, "AdmittanceParams",
                               "Parameters of the variable admittance, eqs. (1)-(3). Defaults: the "
                               "paper's normal condition; k_min = 0.1 k, d_min = 0.5 d.")
      .def(py::init([](double m_, double d, double k, double p_m, double p_d, double p_k,
                       std::optional<double> k_min, std::optional<double> d_min,
                       const Array& M_o_, const Array& D_o_, const Array& K_o_,
                       const std::string& form, const std::string& passivity,
                       double tank_initial, double tank_max, double tank_min, double tank_share) {
             AdmittanceParams params;
             params.m = m_;
             params.d = d;
             params.k = k;
             params.p_m = p_m;
             params.p_d = p_d;
             params.p_k = p_k;
             params.k_min = k_min ? *k_min : default_k_min(k);
             params.d_min = d_min ? *d_min : default_d_min(d);
             params.M_o = vector_arg<3>(M_o_, "AdmittanceParams", "M_o");
             params.D_o = vector_arg<3>(D_o_, "AdmittanceParams", "D_o");
             params.K_o = vector_arg<3>(K_o_, "AdmittanceParams", "K_o");
             params.form = admittance_form_from_name(form);
             params.passivity = passivity_mode_from_name(passivity);
             params.tank_initial = tank_initial;
             params.tank_max = tank_max;
             params.tank_min = tank_min;
             params.tank_share = tank_share;
             params.validate();
             warn_unless_passive(params);
             return params;
           }),
           py::kw_only(), py::arg("m") = paper::kMass, py::arg("d") = paper::kDamping,
           py::arg("k") = paper::kStiffness, py::arg("p_m") = paper::kNormal.p_m,
           py::arg("p_d") = paper::kNormal.p_d, py::arg("p_k") = paper::kNormal.p_k,
           py::arg("k_min") = py::none(), py::arg("d_min") = py::none(),
           py::arg("M_o") = M_o, py::arg("D_o") = D_o, py::arg("K_o") = K_o,
           py::arg("form") = "paper", py::arg("passivity") = "off",
           py::arg("tank_initial") = AdmittanceParams().tank_initial,
           py::arg("tank_max") = AdmittanceParams().tank_max,
           py::arg("tank_min") = AdmittanceParams().tank_min,
           py::arg("tank_share") = AdmittanceParams().tank_share)
      .def_static("paper", &AdmittanceParams::paper, py::arg("condition"),
                  "Sec. IV-B + Table I for condition 'zero', 'normal' or 'high'.")
      .def_static(
          "fields",
          [] {
            py::tuple names(std::size(kFields));
            for (std::size_t i = 0; i < std::size(kFields); ++i) names[i] = py::str(kFields[i]);
            return names;
          },
          "The keyword constructor's arguments in its order, each a field of the same name: "
          "AdmittanceParams(**{name: getattr(p, name) for name in fields()}) rebuilds p.")
      .def_readonly("m", &AdmittanceParams::m, "basic translational mass [kg]")
      .def_readonly("d", &AdmittanceParams::d, "basic translational damping [Ns/m]")
      .def_readonly("k", &AdmittanceParams::k, "basic translational stiffness [N/m]")
      .def_readonly("p_m", &AdmittanceParams::p_m, "mass adaptation gain [kg/m]")
      .def_readonly("p_d", &AdmittanceParams::p_d, "damping adaptation gain [Ns/m^2]")
      .def_readonly("p_k", &AdmittanceParams::p_k, "stiffness adaptation gain [N/m^2]")
      .def_readonly("k_min", &AdmittanceParams::k_min, "stiffness floor [N/m]")
      .def_readonly("d_min", &AdmittanceParams::d_min, "damping floor [Ns/m]")
      .def_property_readonly("M_o", [](const AdmittanceParams& p) { return p.M_o; },
                             "rotational inertia diagonal (3,) [Nm s^2/rad]")
      .def_property_readonly("D_o", [](const AdmittanceParams& p) { return p.D_o; },
                             "rotational damping diagonal (3,) [Nm s/rad]")
      .def_property_readonly("K_o", [](const AdmittanceParams& p) { return p.K_o; },
                             "rotational stiffness diagonal (3,) [Nm/rad]")
      .def_property_readonly("form", [](const AdmittanceParams& p) { return to_string(p.form); },
                             "'paper' (eq. 1 as written) or 'tracking'")
      .def_property_readonly("passivity",
                             [](const AdmittanceParams& p) { return to_string(p.passivity); },
                             "'off' (the paper's law) or 'tank' (energy tank, docs/control.md)")
      .def_readonly("tank_initial", &AdmittanceParams::tank_initial, "tank energy at reset [J]")
      .def_readonly("tank_max", &AdmittanceParams::tank_max, "tank capacity [J]")
      .def_readonly("tank_min", &AdmittanceParams::tank_min, "tank reserve it never pays from [J]")
      .def_readonly("tank_share", &AdmittanceParams::tank_share,
                    "share of the dissipated power that fills the tank [-]")
      .def("__repr__", [](const AdmittanceParams& p) {
        std::ostringstream out;
        out << "AdmittanceParams(m=" << p.m << ", d=" << p.d << ", k=" << p.k << ", p_m=" << p.p_m
            << ", p_d=" << p.p_d << ", p_k=" << p.p_k << ", k_min=" << p.k_min
            << ", d_min=" << p.d_min << ", M_o=[" << p.M_o.transpose() << "], D_o=["
            << p.D_o.transpose() << "], K_o=[" << p.K_o.transpose() << "], form='"
            << to_string(p.form) << "', passivity='" << to_string(p.passivity) << "'";
        if (p.passivity == PassivityMode::Tank) {
          out << ", tank_initial=" << p.tank_initial << ", tank_max=" << p.tank_max
              << ", tank_min=" << p.tank_min << ", tank_share=" << p.tank_share;
        }
        out << ")";
        return out.str();
      });
}

}  // namespace dlomimic::bindings
