#pragma once
// The ONE place that holds the constants of the paper: Rambow et al., "Autonomous Manipulation of
// Deformable Objects based on Teleoperated Demonstrations", IROS 2012, Sec. IV-B and Table I.
// Everything else (AdmittanceParams::paper, the TimeWarp defaults, the Python defaults) reads them.
namespace dlomimic::paper {

// Sec. IV-B: "The standard parameters m, d and k are set to m = 8 kg, d = 600 Ns/m, k = 400 N/m."
inline constexpr double kMass = 8.0;          //!< basic translational mass m [kg]
inline constexpr double kDamping = 600.0;     //!< basic translational damping d [Ns/m]
inline constexpr double kStiffness = 400.0;   //!< basic translational stiffness k [N/m]

// Sec. IV-B: M_o = diag(0.3 0.3 0.3) Nms^2, D_o = diag(40 40 40) Nms, K_o = diag(40 40 40) Nm.
inline constexpr double kRotationalInertia = 0.3;     //!< M_o diagonal [Nm s^2/rad]
inline constexpr double kRotationalDamping = 40.0;    //!< D_o diagonal [Nm s/rad]
inline constexpr double kRotationalStiffness = 40.0;  //!< K_o diagonal [Nm/rad]

// Table I: adaptation gains of eq. (3) per condition.
struct AdaptationGains {
  const char* name;  //!< condition label of Table I
  double p_m;        //!< [kg/m]
  double p_d;        //!< [Ns/m^2]
  double p_k;        //!< [N/m^2]
};
inline constexpr AdaptationGains kZero{"zero", 0.0, 0.0, 0.0};
inline constexpr AdaptationGains kNormal{"normal", 100.0, 500.0, 1000.0};
inline constexpr AdaptationGains kHigh{"high", 500.0, 2500.0, 5000.0};

// Sec. IV-B: "The parameters in (4) ... are set to dtau = 1.2, dtau_min = 0.2 and p_tau = 10 m^-1."
// One unit for all three, the index of eq. (4) counted in samples of the demonstration and
// advanced once per control cycle: the paper's m^-1 for p_tau is samples/(cycle m) here (p_tau |e|
// is an increment in samples/cycle). TimeWarp and TaskRunnerParams take their defaults from here.
inline constexpr double kDeltaTau = 1.2;     //!< nominal index increment [samples/cycle]
inline constexpr double kDeltaTauMin = 0.2;  //!< minimal index increment [samples/cycle]
inline constexpr double kPTau = 10.0;        //!< time-warp gain p_tau [samples/(cycle m)]

// Not in the paper (it gives no values for the saturation bounds of eq. (2)); dlomimic's choice,
// documented in the README ("Core API (control)"): k_min = 0.1 k keeps K positive definite with a
// 10:1 adaptation range; d_min = 0.5 d keeps the direction of the error overdamped
// (zeta = d_min / (2 sqrt(m_e k_min)) >= 1) up to |e| = 5.5 m (normal) and 1.1 m (high).
inline constexpr double kDefaultKMinFraction = 0.1;  //!< k_min = fraction * k
inline constexpr double kDefaultDMinFraction = 0.5;  //!< d_min = fraction * d

}  // namespace dlomimic::paper
