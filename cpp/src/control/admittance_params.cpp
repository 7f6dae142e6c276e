#include "dlomimic/control/admittance_params.hpp"

#include <cmath>
#include <sstream>

#include "dlomimic/error.hpp"

namespace dlomimic {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& requirement, double value) {
  std::ostringstream message;
  message << "AdmittanceParams." << field << " must be " << requirement << ", got " << value;
  throw ParameterError(message.str());
}

std::string number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

void require_positive(const char* field, double value) {
  if (!std::isfinite(value) || value <= 0.0) fail(field, "> 0", value);
}

void require_non_negative(const char* field, double value) {
  if (!std::isfinite(value) || value < 0.0) fail(field, ">= 0", value);
}

void require_positive(const char* field, const Vector3& value) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(value[i]) || value[i] <= 0.0) {
      fail(std::string(field) + "[" + std::to_string(i) + "]", "> 0", value[i]);
    }
  }
}

}  // namespace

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
  require_positive("m", m);
  require_positive("d", d);
  require_positive("k", k);
  require_non_negative("p_m", p_m);
  require_non_negative("p_d", p_d);
  require_non_negative("p_k", p_k);
  if (!std::isfinite(k_min) || k_min <= 0.0 || k_min > k) {
    fail("k_min", "in (0, k] = (0, " + number(k) + "]", k_min);
  }
  if (!std::isfinite(d_min) || d_min <= 0.0 || d_min > d) {
    fail("d_min", "in (0, d] = (0, " + number(d) + "]", d_min);
  }
  require_positive("M_o", M_o);
  require_positive("D_o", D_o);
  require_positive("K_o", K_o);
  if (form != AdmittanceForm::Paper && form != AdmittanceForm::Tracking) {
    throw ParameterError("AdmittanceParams.form must be 'paper' or 'tracking'");
  }
  if (passivity != PassivityMode::Off && passivity != PassivityMode::Tank) {
    throw ParameterError("AdmittanceParams.passivity must be 'off' or 'tank'");
  }
  require_non_negative("tank_min", tank_min);
  if (!std::isfinite(tank_max) || tank_max <= tank_min) {
    fail("tank_max", "finite and > tank_min = " + number(tank_min), tank_max);
  }
  if (!std::isfinite(tank_initial) || tank_initial < tank_min || tank_initial > tank_max) {
    fail("tank_initial", "in [tank_min, tank_max] = [" + number(tank_min) + ", " +
         number(tank_max) + "]", tank_initial);
  }
  if (!std::isfinite(tank_share) || tank_share <= 0.0 || tank_share > 1.0) {
    fail("tank_share", "in (0, 1]", tank_share);
  }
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
