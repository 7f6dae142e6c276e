#pragma once
// Error-dependent translational gains of eqs. (2)-(3) in closed form. With isotropic basic gains,
// R (Kbar + A_k |e|) R^-1 = k I + (k_e - k) r r^T with r = e/|e| and
// k_e = max(k_min, k - p_k |e|): only the direction of the error changes, so no R is built.
// This equals the paper's R(e) construction with a NORMALISED r_y = x x r_x / |x x r_x| (the
// paper's r_y is not unit length) and its footnote (R = I for e = 0 or e along +-x).
#include "dlomimic/control/admittance_params.hpp"

namespace dlomimic {

//! Gains of eq. (2) for one translational error, stored as the values along / across e.
struct AdaptedGains {
  Vector3 direction = Vector3::UnitX();  //!< r = e/|e| (the x axis when e = 0) [-]
  double e_norm = 0.0;                   //!< |e| [m]
  double m_e = 0.0;  //!< mass along e: m + p_m |e| [kg]
  double d_e = 0.0;  //!< damping along e: max(d_min, d - p_d |e|) [Ns/m]
  double k_e = 0.0;  //!< stiffness along e: max(k_min, k - p_k |e|) [N/m]
  double m = 0.0;    //!< mass across e (basic) [kg]
  double d = 0.0;    //!< damping across e (basic) [Ns/m]
  double k = 0.0;    //!< stiffness across e (basic) [N/m]

  Matrix3 M() const { return matrix(m, m_e); }  //!< M(e) [kg]
  Matrix3 D() const { return matrix(d, d_e); }  //!< D(e) [Ns/m]
  Matrix3 K() const { return matrix(k, k_e); }  //!< K(e) [N/m]

  //! (across I + (along - across) r r^T) v without forming the matrix.
  Vector3 apply(double across, double along, const Vector3& v) const {
    return across * v + (along - across) * direction.dot(v) * direction;
  }

 private:
  Matrix3 matrix(double across, double along) const {
    return across * Matrix3::Identity() + (along - across) * direction * direction.transpose();
  }
};

//! Eqs. (2)-(3) for the translational error e [m]. Allocation-free, never throws (params are
//! assumed validated).
AdaptedGains adapted_gains(const AdmittanceParams& params, const Vector3& e);

}  // namespace dlomimic
