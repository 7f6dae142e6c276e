#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dlomimic/control/admittance_params.hpp"
#include "dlomimic/error.hpp"

using namespace dlomimic;

namespace {

std::string message_of(const AdmittanceParams& params) {
  try {
    params.validate();
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(AdmittanceParams, PaperConditionsAreTableOne) {
  const AdmittanceParams zero = AdmittanceParams::paper("zero");
  const AdmittanceParams normal = AdmittanceParams::paper("normal");
  const AdmittanceParams high = AdmittanceParams::paper("high");
  for (const auto* p : {&zero, &normal, &high}) {
    EXPECT_EQ(p->m, 8.0);
    EXPECT_EQ(p->d, 600.0);
    EXPECT_EQ(p->k, 400.0);
    EXPECT_EQ(p->M_o, Vector3::Constant(0.3));
    EXPECT_EQ(p->D_o, Vector3::Constant(40.0));
    EXPECT_EQ(p->K_o, Vector3::Constant(40.0));
    EXPECT_EQ(p->form, AdmittanceForm::Paper);
  }
  EXPECT_EQ(zero.p_m, 0.0);
  EXPECT_EQ(zero.p_d, 0.0);
  EXPECT_EQ(zero.p_k, 0.0);
  EXPECT_EQ(normal.p_m, 100.0);
  EXPECT_EQ(normal.p_d, 500.0);
  EXPECT_EQ(normal.p_k, 1000.0);
  EXPECT_EQ(high.p_m, 500.0);
  EXPECT_EQ(high.p_d, 2500.0);
  EXPECT_EQ(high.p_k, 5000.0);
}

TEST(AdmittanceParams, UnknownConditionNamesTheValidOnes) {
  try {
    AdmittanceParams::paper("medium");
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "AdmittanceParams.paper: condition must be one of 'zero', 'normal', "
                           "'high', got 'medium'");
  }
}

TEST(AdmittanceParams, DefaultSaturationBoundsArePositiveAndBelowTheBasicGains) {
  const AdmittanceParams p;
  EXPECT_DOUBLE_EQ(p.k_min, 40.0);
  EXPECT_DOUBLE_EQ(p.d_min, 300.0);
  EXPECT_NO_THROW(p.validate());
}

TEST(AdmittanceParams, ValidationNamesFieldAndValue) {
  AdmittanceParams p;
  p.k = -1.0;
  EXPECT_EQ(message_of(p), "AdmittanceParams.k must be > 0, got -1");
  p = AdmittanceParams();
  p.p_d = -2.5;
  EXPECT_EQ(message_of(p), "AdmittanceParams.p_d must be >= 0, got -2.5");
  p = AdmittanceParams();
  p.k_min = 500.0;
  EXPECT_EQ(message_of(p), "AdmittanceParams.k_min must be in (0, k] = (0, 400], got 500");
  p = AdmittanceParams();
  p.d_min = 0.0;
  EXPECT_EQ(message_of(p), "AdmittanceParams.d_min must be in (0, d] = (0, 600], got 0");
  p = AdmittanceParams();
  p.M_o[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message_of(p), "AdmittanceParams.M_o[1] must be > 0, got nan");
}

TEST(AdmittanceParams, FormNames) {
  EXPECT_EQ(admittance_form_from_name("tracking"), AdmittanceForm::Tracking);
  EXPECT_STREQ(to_string(AdmittanceForm::Paper), "paper");
  EXPECT_THROW(admittance_form_from_name("absolute"), ParameterError);
}
