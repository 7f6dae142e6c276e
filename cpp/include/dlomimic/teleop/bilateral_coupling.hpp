#pragma once
// The bilateral teleoperation coupling of the paper (Sec. IV-A-4, after [13]): position-based
// admittance control on both sides of ONE virtual admittance.
//
//   virtual admittance   M_v a_v + D_v v_v = f_master + f_slave        (6-DoF, base frame)
//   master (haptic device, admittance type, force input): position-tracks x_v, so x_master = x_v
//   slave (robot, position input) tracks x_v through an additional impedance
//                        M_s e'' + D_s e' + K_s e = f_slave,  x_slave_cmd = x_v (+) e
//
// f_master is the force the operator's hand applies to the master handle; f_slave is the external
// wrench measured ON the slave end-effector (the environment, e.g. a wall or the tube's weight).
// Both act on the same virtual mass, so at rest f_master = -f_slave: the device pushes back on the
// hand with exactly the contact force (the operator feels the environment), and the slave command
// sits e = K_s^-1 f_slave away from the virtual admittance (compliance against stiff
// environments: the slave yields by f/K_s instead of pressing its full position error into a
// wall).
//
// Rotation: the same equations on SO(3). The virtual orientation q_v integrates the angular
// velocity w_v (q_v+ = exp(dt w_v+) q_v, base frame); the slave offset is the rotation vector
// e_r with q_slave_cmd = exp(e_r) q_v, integrated as a vector (it stays small: |e_r| = |tau|/K_so).
//
// Integration: linearly implicit Euler, the same scheme as the core's VariableAdmittance
// (variable_admittance.hpp), written out here because the virtual admittance has no stiffness and
// no reference (VariableAdmittance requires K > 0 and a set-point):
//   v+ = (M_v v + dt f) / (M_v + dt D_v),                       x_v+ = x_v + dt v+
//   e'+ = (M_s e' + dt (f_s - K_s e)) / (M_s + dt D_s + dt^2 K_s),  e+ = e + dt e'+
// Unconditionally stable for dt > 0; the fixed points are exactly v = f / D_v (free space) and
// e = f_s / K_s. Per-cycle calls never allocate and never throw.
#include "dlomimic/error.hpp"
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

//! Parameters of the bilateral coupling. Isotropic (one scalar per translation / rotation).
struct BilateralCouplingParams {
  // ---- the virtual admittance both forces act on
  double mass = 3.0;                //!< virtual mass M_v [kg]
  double damping = 60.0;            //!< virtual damping D_v [Ns/m] (time constant M_v/D_v = 0.05 s)
  double inertia = 0.03;            //!< virtual rotational inertia [Nms^2/rad]
  double rotational_damping = 1.5;  //!< virtual rotational damping [Nms/rad]
  // ---- the additional slave-side impedance (compliance against stiff environments)
  double slave_mass = 1.0;                     //!< M_s [kg]
  double slave_damping = 300.0;                //!< D_s [Ns/m] (overdamped, zeta = 3.4: no ringing
                                               //!< against the position-controlled robot's lag)
  double slave_stiffness = 2000.0;             //!< K_s [N/m]
  double slave_inertia = 0.01;                 //!< rotational M_so [Nms^2/rad]
  double slave_rotational_damping = 3.0;       //!< rotational D_so [Nms/rad] (zeta = 3.4)
  double slave_rotational_stiffness = 20.0;    //!< rotational K_so [Nm/rad]

  //! Throws ParameterError naming the first field that is not finite and > 0, with its value.
  void validate() const;
};

//! The state of the coupling after a step (all base frame).
struct BilateralCouplingState {
  Vector7 master_pose = Vector7::Zero();  //!< master handle pose = virtual admittance pose [m]
  Vector6 master_twist = Vector6::Zero(); //!< twist of the virtual admittance [m/s, rad/s]
  Vector7 slave_command = Vector7::Zero();//!< pose command of the slave robot [m]
  Vector6 slave_offset = Vector6::Zero(); //!< [e; e_r] slave command relative to x_v [m, rad]
  Vector6 feedback = Vector6::Zero();     //!< wrench the master device applies to the hand:
                                          //!< f_slave - M_v a_v - D_v v_v (= -f_master); at rest
                                          //!< the slave's contact wrench [N, Nm]
};

class BilateralCoupling {
 public:
  //! Validates params (throws ParameterError) and resets to the identity pose at rest.
  explicit BilateralCoupling(const BilateralCouplingParams& params = BilateralCouplingParams());

  //! Master, virtual admittance and slave command at `pose` [x y z qw qx qy qz] (quaternion
  //! normalised), at rest, zero slave offset. InvalidInput (state unchanged) if not finite or the
  //! quaternion is zero.
  Status reset(const Vector7& pose);

  //! One period dt [s]: f_master = wrench of the hand on the master handle, f_slave = external
  //! wrench measured on the slave end-effector (both [N, Nm], base frame). InvalidInput (state
  //! unchanged, fault() names the argument) for non-finite input or dt <= 0.
  Status step(const Vector6& f_master, const Vector6& f_slave, double dt);

  const BilateralCouplingState& state() const { return state_; }
  const Vector7& master_pose() const { return state_.master_pose; }
  const Vector7& slave_command() const { return state_.slave_command; }
  const BilateralCouplingParams& params() const { return params_; }
  //! Name of the offending argument of the last InvalidInput ("" after Ok).
  const char* fault() const { return fault_; }

 private:
  void publish();

  BilateralCouplingParams params_;
  BilateralCouplingState state_;
  Vector3 position_ = Vector3::Zero();              // x_v [m]
  Quaternion orientation_ = Quaternion::Identity(); // q_v
  Vector3 v_ = Vector3::Zero();                     // [m/s]
  Vector3 w_ = Vector3::Zero();                     // [rad/s]
  Vector3 e_ = Vector3::Zero(), ed_ = Vector3::Zero();    // slave offset [m], [m/s]
  Vector3 er_ = Vector3::Zero(), erd_ = Vector3::Zero();  // [rad], [rad/s]
  const char* fault_ = "";
};

}  // namespace dlomimic
