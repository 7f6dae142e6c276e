#pragma once
// Passivity of the variable admittance of eqs. (1)-(3) (docs/control.md derives all of this):
// the storage function, the speed bound under which the paper's law is passive, and the per-step
// energy account that VariableAdmittance keeps.
//
// Storage: S = 1/2 u^T M u + V(e) + 1/2 w^T M_o w + 1/2 e_r^T K_o e_r, where M is the mass the
// step renders and V(e) = integral_0^|e| k_e(s) s ds is the potential of the stiffness force
// K(e) e = k_e(|e|) e (a radial field, so the stiffness adaptation is conservative).
// Continuous balance (reference at rest): dS/dt = e_f . u - u^T D u + 1/2 u^T M' u.
#include "dlomimic/control/admittance_params.hpp"

namespace dlomimic {

//! One step's energy account. The discrete balance that closes to rounding is
//!   storage - storage_previous = dt (power_port + power_reference - power_dissipated
//!                                    + power_gain - power_numerical).
//! storage_previous is the storage after the previous step (for the first step after a reset:
//! S at the reset state with the first step's error and mass).
struct EnergyAccount {
  double storage = 0.0;           //!< S after the step [J]
  double storage_previous = 0.0;  //!< S after the previous step (see above) [J]
  //! e_f . [u; w] with the step's wrench error and the new velocity the damping acts on
  //! (absolute in the paper form, relative to the reference in the tracking form) [W]
  double power_port = 0.0;
  //! What the motion of the reference since the previous step put into the potential (V and
  //! the rotational spring) / dt; 0 when the reference is at rest (paper form) or moves at
  //! constant velocity (tracking form) [W]
  double power_reference = 0.0;
  double power_dissipated = 0.0;  //!< u^T D(e) u + w^T D_o w with the new velocities [W]
  //! 1/2 u^T (M_step - M_previous) u / dt: the switch of the rendered mass to the step's error,
  //! at the velocity the switch happens at (the discrete 1/2 u^T M' u); with the tank, only the
  //! part the tank paid for [W]
  double power_gain = 0.0;
  //! The linearly implicit Euler's own dissipation: 1/2 du^T M du + 1/2 dw^T M_o dw + the
  //! stiffness terms (non-negative to second order in the step, docs/control.md) [W]
  double power_numerical = 0.0;
  double tank = 0.0;  //!< tank energy after the step (NaN when passivity is "off") [J]
  //! Positive mass-switch energy the tank could not pay and the step withheld [J]
  double withheld = 0.0;
};

//! V(s) = integral_0^s max(k_min, k - p_k t) t dt in closed form [J], s = |e| [m] >= 0.
double stiffness_potential(const AdmittanceParams& params, double s);

//! The speed [m/s] of the end-effector relative to its reference below which eqs. (1)-(3) are
//! passive for every error and direction: min over the direction cosine a in (0, 1] of
//!   2 (d_min a^2 + d (1 - a^2)) / (p_m a (2 - a^2))   (docs/control.md).
//! +inf when p_m = 0. Throws ParameterError for invalid params.
double passivity_bound(const AdmittanceParams& params);

}  // namespace dlomimic
