#pragma once
// Parameters of the variable admittance of eqs. (1)-(3) (Sec. III-A) and the form of eq. (1).
#include <string>

#include "dlomimic/control/paper_constants.hpp"
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

//! Which admittance eq. (1) renders.
enum class AdmittanceForm {
  //! Eq. (1) as written: M x'' + D x' + K e = e_f, inertia and damping on the ABSOLUTE motion of
  //! the end-effector; it lags a reference moving at v by about K^-1 D v.
  Paper = 0,
  //! M e'' + D e' + K e = e_f with e' = x' - x_d' (reference velocity = finite difference of
  //! successive pose_d): no lag at constant reference velocity.
  Tracking = 1,
};

//! What keeps eq. (1) passive when its gains change (docs/control.md).
enum class PassivityMode {
  //! Nothing: the paper's law as written (passive below passivity_bound(), not above).
  Off = 0,
  //! An energy tank (after Ferraguti et al., ICRA 2013) fed by tank_share of the dissipated
  //! power; it pays for every positive energy of the mass variation, and a variation it cannot
  //! pay without going below tank_min is withheld (the mass keeps the part it cannot pay for).
  Tank = 1,
};

//! "paper" / "tracking".
const char* to_string(AdmittanceForm form);
//! Parses "paper" / "tracking"; anything else throws ParameterError listing the valid names.
AdmittanceForm admittance_form_from_name(const std::string& name);
//! "off" / "tank".
const char* to_string(PassivityMode mode);
//! Parses "off" / "tank"; anything else throws ParameterError listing the valid names.
PassivityMode passivity_mode_from_name(const std::string& name);

//! Variable admittance parameters. Defaults: the paper's "normal" condition (Sec. IV-B, Table I)
//! and dlomimic's saturation bounds (paper_constants.hpp).
struct AdmittanceParams {
  double m = paper::kMass;              //!< basic translational mass m [kg]
  double d = paper::kDamping;           //!< basic translational damping d [Ns/m]
  double k = paper::kStiffness;         //!< basic translational stiffness k [N/m]
  double p_m = paper::kNormal.p_m;      //!< mass adaptation gain of eq. (3) [kg/m]
  double p_d = paper::kNormal.p_d;      //!< damping adaptation gain of eq. (3) [Ns/m^2]
  double p_k = paper::kNormal.p_k;      //!< stiffness adaptation gain of eq. (3) [N/m^2]
  double k_min = paper::kDefaultKMinFraction * paper::kStiffness;  //!< stiffness floor [N/m]
  double d_min = paper::kDefaultDMinFraction * paper::kDamping;    //!< damping floor [Ns/m]
  Vector3 M_o = Vector3::Constant(paper::kRotationalInertia);   //!< rotational inertia diag [Nms^2/rad]
  Vector3 D_o = Vector3::Constant(paper::kRotationalDamping);   //!< rotational damping diag [Nms/rad]
  Vector3 K_o = Vector3::Constant(paper::kRotationalStiffness); //!< rotational stiffness diag [Nm/rad]
  AdmittanceForm form = AdmittanceForm::Paper;  //!< which form of eq. (1) is rendered
  // Energy tank (passivity = Tank only; docs/control.md explains the defaults: the tank starts
  // half full, holds at most the kinetic energy of the basic mass at 0.5 m/s, and keeps a
  // reserve so that it never empties).
  PassivityMode passivity = PassivityMode::Off;  //!< what keeps the varying gains passive
  double tank_initial = 0.5;  //!< tank energy at reset [J]
  double tank_max = 1.0;      //!< the tank stores nothing beyond this [J]
  double tank_min = 0.01;     //!< the tank never pays below this [J]
  double tank_share = 1.0;    //!< share of the dissipated power that fills the tank [-]

  //! Throws ParameterError naming the first invalid field and its value: m, d, k > 0; p_m, p_d,
  //! p_k >= 0; 0 < k_min <= k; 0 < d_min <= d; M_o, D_o, K_o > 0; 0 <= tank_min <= tank_initial
  //! <= tank_max, tank_min < tank_max; 0 < tank_share <= 1; everything finite.
  void validate() const;

  //! Sec. IV-B + Table I for condition "zero", "normal" or "high" (k_min, d_min: the defaults).
  //! Throws ParameterError for any other name.
  static AdmittanceParams paper(const std::string& condition);
};

//! dlomimic's default stiffness floor for a basic stiffness k [N/m].
inline double default_k_min(double k) { return paper::kDefaultKMinFraction * k; }
//! dlomimic's default damping floor for a basic damping d [Ns/m].
inline double default_d_min(double d) { return paper::kDefaultDMinFraction * d; }

}  // namespace dlomimic
