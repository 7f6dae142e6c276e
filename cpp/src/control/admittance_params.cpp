#include "dlomimic/control/admittance_params.hpp"

#include <cmath>
#include <sstream>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic {
const char* to_string(AdmittanceForm form) {
  switch (form) {
    case AdmittanceForm::Paper: return "paper";
    case AdmittanceForm::Tracking: return "tracking";
  }
  return "unknown";
}

AdmittanceForm admittance_form_from_name(const std::string& name) {
  if (name == "paper") return AdmittanceForm::Paper;
  if (name == "tracking") return AdmittanceForm::Tracking;
  throw ParameterError("AdmittanceParams.form must be one of 'paper', 'tracking', got '" + name +
                       "'");
}

const char* to_string(PassivityMode mode) {
  switch (mode) {
    case PassivityMode::Off: return "off";
    case PassivityMode::Tank: return "tank";
  }
  return "unknown";
}

PassivityMode passivity_mode_from_name(const std::string& name) {
  if (name == "off") return PassivityMode::Off;
  if (name == "tank") return PassivityMode::Tank;
  throw ParameterError("AdmittanceParams.passivity must be one of 'off', 'tank', got '" + name +
                       "'");
}

void AdmittanceParams::validate() const {
  // These messages say "must be > 0" (the tests fix that wording); NaN fails every check.
  const auto finite = [](double v) { return std::isfinite(v); };
  const auto field = [](const std::string& name) { return "AdmittanceParams." + name; };
  require::that(finite(m) && m > 0.0, field("m"), m, "> 0");
  require::that(finite(d) && d > 0.0, field("d"), d, "> 0");
  require::that(finite(k) && k > 0.0, field("k"), k, "> 0");
  require::that(finite(p_m) && p_m >= 0.0, field("p_m"), p_m, ">= 0");
  require::that(finite(p_d) && p_d >= 0.0, field("p_d"), p_d, ">= 0");
  require::that(finite(p_k) && p_k >= 0.0, field("p_k"), p_k, ">= 0");
  require::that(finite(k_min) && k_min > 0.0 && k_min <= k, field("k_min"), k_min,
                "in (0, k] = (0, " + require::format(k) + "]");
  require::that(finite(d_min) && d_min > 0.0 && d_min <= d, field("d_min"), d_min,
                "in (0, d] = (0, " + require::format(d) + "]");
  for (const auto& [name, diagonal] : {std::pair<const char*, const Vector3&>{"M_o", M_o}, {"D_o", D_o}, {"K_o", K_o}}) {
    for (int i = 0; i < 3; ++i) {
      require::that(finite(diagonal[i]) && diagonal[i] > 0.0,
                    field(std::string(name) + "[" + std::to_string(i) + "]"), diagonal[i], "> 0");
    }
  }
  if (form != AdmittanceForm::Paper && form != AdmittanceForm::Tracking) {
    throw ParameterError("AdmittanceParams.form must be 'paper' or 'tracking'");
  }
  if (passivity != PassivityMode::Off && passivity != PassivityMode::Tank) {
    throw ParameterError("AdmittanceParams.passivity must be 'off' or 'tank'");
  }
  require::that(finite(tank_min) && tank_min >= 0.0, field("tank_min"), tank_min, ">= 0");
  require::that(finite(tank_max) && tank_max > tank_min, field("tank_max"), tank_max,
                "finite and > tank_min = " + require::format(tank_min));
  require::that(finite(tank_initial) && tank_initial >= tank_min && tank_initial <= tank_max,
                field("tank_initial"), tank_initial,
                "in [tank_min, tank_max] = [" + require::format(tank_min) + ", " +
                    require::format(tank_max) + "]");
  require::that(finite(tank_share) && tank_share > 0.0 && tank_share <= 1.0, field("tank_share"),
                tank_share, "in (0, 1]");
}

AdmittanceParams AdmittanceParams::paper(const std::string& condition) {
  AdmittanceParams params;  // the defaults are Sec. IV-B with the normal gains
  const paper::AdaptationGains* gains = nullptr;
  for (const auto* candidate : {&paper::kZero, &paper::kNormal, &paper::kHigh}) {
    if (condition == candidate->name) gains = candidate;
  }
  if (gains == nullptr) {
    throw ParameterError("AdmittanceParams.paper: condition must be one of 'zero', 'normal', "
                         "'high', got '" + condition + "'");
  }
  params.p_m = gains->p_m;
  params.p_d = gains->p_d;
  params.p_k = gains->p_k;
  params.validate();
  return params;
}

}  // namespace dlomimic
