#pragma once
// The variable admittance of eq. (1) (Sec. III-A): a position-based admittance that turns the
// wrench error into a commanded end-effector pose.
//
// Sign convention: the wrench is the external wrench ON the end-effector and e_f = f - f_d drives
// the admittance, so at rest K(e) e = e_f: a positive external force along +z moves the command
// towards +z (the end-effector yields to what pushes it).
//
// Integration (per step, gains frozen at the error of the step's start): linearly implicit Euler,
//   u+ = (M + dt D + dt^2 K)^-1 (M u + dt (e_f - K e)),  x+ = x + dt (u+ + v_d)
// where u is the velocity the damping acts on (absolute x' in the paper form, e' = x' - x_d' in
// the tracking form, v_d = 0 in the paper form). It is backward Euler in the velocity and the
// stiffness, so it is stable for any dt > 0 (the explicit scheme needs dt < 2 m/d); at 1 kHz its
// numerical damping is negligible (omega dt ~ 0.007). M, D, K share the eigenbasis of e, so the
// 3x3 solve is closed form. Rotation: the same per axis with the constant diagonal M_o, D_o, K_o on
// the orientation error e_r = log(q q_d^-1) (base frame), q+ = exp(dt w+) q.
//
// Energy (passivity.hpp, docs/control.md): every step keeps an EnergyAccount whose terms close
// the discrete balance. The rendered mass M is switched to M(e) at the start of each step; with
// passivity = Tank the tank pays for the switch, and a switch it cannot pay is withheld in part
// (M moves towards M(e) only as far as paid; the 3x3 solve is then a general one).
// passivity = Off computes exactly what it computed before the account existed.
#include "dlomimic/control/adapted_gains.hpp"
#include "dlomimic/control/passivity.hpp"
#include "dlomimic/error.hpp"

namespace dlomimic {

class VariableAdmittance {
 public:
  //! Validates params (throws ParameterError) and resets to the identity pose at rest.
  explicit VariableAdmittance(const AdmittanceParams& params);

  //! Sets the admittance state to pose [x y z qw qx qy qz] (quaternion normalised) moving with
  //! twist [vx vy vz wx wy wz] (base frame, [m/s], [rad/s]); the reference is taken as at rest
  //! until the second step. InvalidInput (state unchanged) if not finite or the quaternion is 0.
  Status reset(const Vector7& pose, const Vector6& twist = Vector6::Zero());

  //! One control period dt [s] towards the reference pose_d / wrench_d given the measured
  //! external wrench (all base frame). Writes the next pose command into pose_cmd. On a non-finite
  //! input or dt <= 0: InvalidInput, the state is unchanged and pose_cmd holds the last command.
  Status step(const Vector7& pose_d, const Vector6& wrench_d, const Vector6& wrench, double dt,
              Vector7& pose_cmd);

  const AdmittanceParams& params() const { return params_; }
  //! Current commanded pose [x y z qw qx qy qz].
  const Vector7& pose() const { return pose_cmd_; }
  //! Absolute twist of the commanded pose [m/s, rad/s], base frame.
  const Vector6& twist() const { return twist_; }
  //! Error [e; e_r] of the last step (commanded pose before the step vs. pose_d) [m, rad].
  const Vector6& error() const { return error_; }
  //! Translational gains of the last step (eqs. 2-3 at error().head<3>()).
  const AdaptedGains& gains() const { return gains_; }
  //! Energy account of the last step (all zero after reset except tank).
  const EnergyAccount& energy() const { return energy_; }
  //! Translational mass the last step rendered [kg] (M(e) unless the tank withheld a change).
  const Matrix3& mass() const { return mass_; }
  //! Name of the offending argument of the last InvalidInput ("" after Ok).
  const char* fault() const { return fault_; }

 private:
  AdmittanceParams params_;
  Vector3 position_ = Vector3::Zero();                 // [m]
  Quaternion orientation_ = Quaternion::Identity();
  Vector3 u_ = Vector3::Zero();   // velocity the damping acts on [m/s] (see header comment)
  Vector3 w_ = Vector3::Zero();   // same for rotation [rad/s]
  Vector3 previous_position_d_ = Vector3::Zero();  // tracking form: for the reference velocity
  Quaternion previous_orientation_d_ = Quaternion::Identity();
  bool has_previous_reference_ = false;
  Vector7 pose_cmd_ = Vector7::Zero();
  Vector6 twist_ = Vector6::Zero();
  Vector6 error_ = Vector6::Zero();
  AdaptedGains gains_;
  // Energy account state.
  Matrix3 mass_ = Matrix3::Identity();  // rendered translational mass [kg]
  bool first_step_ = true;              // the next step starts the storage at its own error
  double tank_ = 0.0;                   // tank energy [J] (NaN when passivity is off)
  double storage_ = 0.0;                // S after the last step [J]
  double potential_end_ = 0.0;          // V + rotational spring after the last step [J]
  EnergyAccount energy_;
  const char* fault_ = "";
};

}  // namespace dlomimic
