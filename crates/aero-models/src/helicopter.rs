//! `Helicopter2DOF`: the Quanser Aero plant, eqs. (1)–(7) of the paper, and hardware-like
//! effects beyond them, each a parameter and all off by default: a first-order lag
//! from each motor's voltage to its thrust voltage, a thrust-vs-voltage nonlinearity, and
//! smoothed Coulomb friction on both axes.
//!
//! States x = [ϑ, ψ, ϑ̇, ψ̇] (eq. 1) and the two motors' thrust voltages are the outputs; inputs
//! are the voltages that reach the motors (already quantized, eq. 36). Inside a doStep the
//! inputs are held and the ODE is integrated with classical RK4 in as many equal substeps as
//! its error estimate asks for (`fmu_core::solver`), landing exactly on t + h. With every effect off
//! (the defaults) a step integrates the four states of eq. (1) alone, with exactly the
//! arithmetic of the ideal plant; with any effect on, all six.

use fmu_core::model::{DefaultExperiment, Model, ModelInfo, StepFailure};
use fmu_core::solver::{self, Tolerance};
use fmu_core::variables::Variable;

pub const U1: u32 = 0;
pub const U2: u32 = 1;
pub const PITCH: u32 = 2;
pub const YAW: u32 = 3;
pub const PITCH_RATE: u32 = 4;
pub const YAW_RATE: u32 = 5;
pub const M: u32 = 6;
pub const G: u32 = 7;
pub const L_CM: u32 = 8;
pub const I_P: u32 = 9;
pub const I_Y: u32 = 10;
pub const D_VP: u32 = 11;
pub const D_VY: u32 = 12;
pub const K_PP: u32 = 13;
pub const K_PY: u32 = 14;
pub const K_YP: u32 = 15;
pub const K_YY: u32 = 16;
pub const PHI2_PRINTED: u32 = 17;
pub const SOLVER_TOLERANCE: u32 = 18;
pub const THETA1: [u32; 3] = [19, 20, 21];
pub const THETA2: [u32; 2] = [22, 23];
pub const BETA11: u32 = 24;
pub const BETA12: u32 = 25;
pub const BETA21: u32 = 26;
pub const BETA22: u32 = 27;
/// The thrust voltages v1, v2 of the motor lags (continuous states).
pub const MOTOR_VOLTAGE: [u32; 2] = [32, 33];
pub const DER_MOTOR_VOLTAGE: [u32; 2] = [34, 35];
pub const MOTOR_TIME_CONSTANT: [u32; 2] = [36, 37];
pub const THRUST_NONLINEARITY: u32 = 38;
pub const THRUST_REFERENCE_VOLTAGE: u32 = 39;
pub const COULOMB_PITCH: u32 = 40;
pub const COULOMB_YAW: u32 = 41;
pub const COULOMB_SMOOTHING_VELOCITY: u32 = 42;
/// The states of eq. (1): the outputs the controller reads, and all that the ideal plant
/// integrates.
pub const MECHANICAL_STATES: [u32; 4] = [PITCH, YAW, PITCH_RATE, YAW_RATE];
/// Every continuous state (Model Exchange): eq. (1)'s, then the motor lags'.
pub const STATES: [u32; 6] = [PITCH, YAW, PITCH_RATE, YAW_RATE, MOTOR_VOLTAGE[0], MOTOR_VOLTAGE[1]];
/// Derivatives of the states, in the order of `STATES`.
pub const DER: [u32; 6] = [28, 29, 30, 31, DER_MOTOR_VOLTAGE[0], DER_MOTOR_VOLTAGE[1]];

/// The physical set that reproduces the paper's initial estimates exactly (the paper's
/// simulation assumed β = β̂(0)); derived here in full double precision because rounded values
/// make the yaw, which has no restoring force, drift by 1e-4 rad in 20 s.
pub mod defaults {
    pub const G: f64 = 9.81;
    pub const M: f64 = 1.07;
    pub const L_CM: f64 = 0.0007 * G / 1.8436;
    /// J = I_p + m·l_cm², the pitch inertia about the pivot; chosen so that θ1,3 = 0.0007.
    pub const J: f64 = M * L_CM * L_CM / 0.0007;
    pub const I_P: f64 = J - M * L_CM * L_CM;
    pub const I_Y: f64 = J;
    pub const D_VP: f64 = 0.322 * J;
    pub const D_VY: f64 = 0.4374 * I_Y;
    pub const K_PP: f64 = 0.0506 * J;
    pub const K_PY: f64 = 0.0506 * J;
    pub const K_YP: f64 = 0.0645 * I_Y;
    pub const K_YY: f64 = 0.081 * I_Y;
    /// The motor's nominal voltage, Quanser Aero 2 User Manual, Table 2 (V_nom = 18 V, also
    /// the amplifier's recommended output range): where the nonlinear thrust map meets the
    /// linear one of eqs. (6)–(7).
    pub const THRUST_REFERENCE_VOLTAGE: f64 = 18.0;
    /// An assumption (no figure is published): well below the rates of the paper's tracking
    /// task, so that the smoothed friction is close to sign(ω) wherever the axis moves.
    pub const COULOMB_SMOOTHING_VELOCITY: f64 = 0.01;
}

/// The number of variables; the value array has one slot per value reference.
pub const N: usize = 43;

pub static VARIABLES: [Variable; N] = [
    Variable::input(U1, "u1", 0.0, "Voltage applied to the main (pitch) motor, q(u1)").unit("V"),
    Variable::input(U2, "u2", 0.0, "Voltage applied to the tail (yaw) motor, q(u2)").unit("V"),
    Variable::state_output(PITCH, "pitch", 0.0, "Pitch angle x1 = ϑ (eq. 1); start value is ϑ(0)")
        .unit("rad").display("deg").depends_on(&[PITCH]),
    Variable::state_output(YAW, "yaw", 0.0, "Yaw angle x2 = ψ (eq. 1); start value is ψ(0)")
        .unit("rad").display("deg").depends_on(&[YAW]),
    Variable::state_output(PITCH_RATE, "pitch_rate", 0.0, "Pitch rate x3 (eq. 1); start value is x3(0)")
        .unit("rad/s").depends_on(&[PITCH_RATE]),
    Variable::state_output(YAW_RATE, "yaw_rate", 0.0, "Yaw rate x4 (eq. 1); start value is x4(0)")
        .unit("rad/s").depends_on(&[YAW_RATE]),
    Variable::parameter(M, "m", defaults::M, "Total mass of the Aero body").unit("kg").min(0.0),
    Variable::parameter(G, "g", defaults::G, "Gravitational acceleration").unit("m/s2").min(0.0),
    Variable::parameter(L_CM, "l_cm", defaults::L_CM, "Distance from the pivot to the centre of mass").unit("m").min(0.0),
    Variable::parameter(I_P, "I_p", defaults::I_P, "Pitch moment of inertia about the centre of mass").unit("kg.m2").min(0.0),
    Variable::parameter(I_Y, "I_y", defaults::I_Y, "Yaw moment of inertia").unit("kg.m2").min(0.0),
    Variable::parameter(D_VP, "D_Vp", defaults::D_VP, "Viscous damping of pitch (the true plant's viscous friction; the controller's estimate of it may differ)").unit("N.m.s/rad").min(0.0),
    Variable::parameter(D_VY, "D_Vy", defaults::D_VY, "Viscous damping of yaw (the true plant's viscous friction; the controller's estimate of it may differ)").unit("N.m.s/rad").min(0.0),
    Variable::parameter(K_PP, "K_pp", defaults::K_PP, "Thrust torque gain, main motor on pitch").unit("N.m/V"),
    Variable::parameter(K_PY, "K_py", defaults::K_PY, "Cross thrust torque gain, tail motor on pitch").unit("N.m/V"),
    Variable::parameter(K_YP, "K_yp", defaults::K_YP, "Cross thrust torque gain, main motor on yaw").unit("N.m/V"),
    Variable::parameter(K_YY, "K_yy", defaults::K_YY, "Thrust torque gain, tail motor on yaw").unit("N.m/V"),
    Variable::flag(PHI2_PRINTED, "phi2_printed", false,
        "false: Coriolis term x3*x4 of the Euler-Lagrange derivation in phi2 (eq. 4); true: the paper's printed x2*x4"),
    Variable::parameter(SOLVER_TOLERANCE, "solver_tolerance", 1e-10,
        "Bound on the estimated local error of each internal RK4 substep, relative to max(1, |x|); sets how many equal substeps a doStep takes (one at 1-5 ms by default)").range(1e-14, 1e-3),
    Variable::calculated(THETA1[0], "theta1_1", "θ1,1 = D_Vp/(I_p + m l_cm²), eq. (5)").unit("1/s"),
    Variable::calculated(THETA1[1], "theta1_2", "θ1,2 = m g l_cm/(I_p + m l_cm²), eq. (5)").unit("1/s2"),
    Variable::calculated(THETA1[2], "theta1_3", "θ1,3 = m l_cm²/(I_p + m l_cm²), eq. (5)"),
    Variable::calculated(THETA2[0], "theta2_1", "θ2,1 = D_Vy/I_y, eq. (5)").unit("1/s"),
    Variable::calculated(THETA2[1], "theta2_2", "θ2,2 = 2 m l_cm²/I_y, eq. (5)"),
    Variable::calculated(BETA11, "beta11", "β1,1 = K_pp/(I_p + m l_cm²), eq. (6)"),
    Variable::calculated(BETA12, "beta12", "β1,2 = K_py/(I_p + m l_cm²), eq. (6)"),
    Variable::calculated(BETA21, "beta21", "β2,1 = K_yp/I_y, eq. (7)"),
    Variable::calculated(BETA22, "beta22", "β2,2 = K_yy/I_y, eq. (7)"),
    Variable::derivative(DER[0], "der(pitch)", PITCH, "dx1/dt = x3, eq. (3)").unit("rad/s").depends_on(&[PITCH_RATE]),
    Variable::derivative(DER[1], "der(yaw)", YAW, "dx2/dt = x4, eq. (3)").unit("rad/s").depends_on(&[YAW_RATE]),
    Variable::derivative(DER[2], "der(pitch_rate)", PITCH_RATE, "dx3/dt = phi1' theta1 + beta11 u1 + beta12 u2, eq. (3)")
        .unit("rad/s2").depends_on(&[U1, U2, PITCH, PITCH_RATE, YAW_RATE, MOTOR_VOLTAGE[0], MOTOR_VOLTAGE[1]]),
    Variable::derivative(DER[3], "der(yaw_rate)", YAW_RATE, "dx4/dt = phi2' theta2 - beta21 u1 + beta22 u2, eq. (3); depends on yaw only with phi2_printed")
        .unit("rad/s2").depends_on(&[U1, U2, PITCH, YAW, PITCH_RATE, YAW_RATE, MOTOR_VOLTAGE[0], MOTOR_VOLTAGE[1]]),
    Variable::state_output(MOTOR_VOLTAGE[0], "motor_voltage_1", 0.0,
        "Thrust voltage v1 of the main motor's lag, dv1/dt = (u1 - v1)/motor_time_constant_1; start value is v1(0). Unused and constant while motor_time_constant_1 = 0 (the thrust then follows u1)")
        .unit("V").depends_on(&[MOTOR_VOLTAGE[0]]),
    Variable::state_output(MOTOR_VOLTAGE[1], "motor_voltage_2", 0.0,
        "Thrust voltage v2 of the tail motor's lag, dv2/dt = (u2 - v2)/motor_time_constant_2; start value is v2(0). Unused and constant while motor_time_constant_2 = 0 (the thrust then follows u2)")
        .unit("V").depends_on(&[MOTOR_VOLTAGE[1]]),
    Variable::derivative(DER[4], "der(motor_voltage_1)", MOTOR_VOLTAGE[0], "dv1/dt = (u1 - v1)/motor_time_constant_1, 0 while motor_time_constant_1 = 0")
        .unit("V/s").depends_on(&[U1, MOTOR_VOLTAGE[0]]),
    Variable::derivative(DER[5], "der(motor_voltage_2)", MOTOR_VOLTAGE[1], "dv2/dt = (u2 - v2)/motor_time_constant_2, 0 while motor_time_constant_2 = 0")
        .unit("V/s").depends_on(&[U2, MOTOR_VOLTAGE[1]]),
    Variable::parameter(MOTOR_TIME_CONSTANT[0], "motor_time_constant_1", 0.0,
        "Time constant T1 of the first-order lag from u1 to the main motor's thrust voltage; 0 = off (thrust follows u1 at once, the paper's model). Typical: 0.02-0.1 s (Quanser Aero 2 manual, Table 2: R_m J_m/(k_t k_m) = 0.019 s for the bare rotor; the propeller's inertia, not published, lengthens it: an assumption)")
        .unit("s").min(0.0),
    Variable::parameter(MOTOR_TIME_CONSTANT[1], "motor_time_constant_2", 0.0,
        "Time constant T2 of the first-order lag from u2 to the tail motor's thrust voltage; 0 = off. Typical values as for motor_time_constant_1")
        .unit("s").min(0.0),
    // Outside [0, 1] the map g is not monotone (ε > 1 reverses the thrust near 0 V) or grows
    // slower than linearly at large voltages (ε < 0), neither a propeller's.
    Variable::parameter(THRUST_NONLINEARITY, "thrust_nonlinearity", 0.0,
        "epsilon in [0, 1] of the thrust map g(v) = (1 - epsilon) v + epsilon v|v|/thrust_reference_voltage that replaces each voltage in the thrust terms of eq. (3); 0 = linear (off), 1 = thrust proportional to v|v| (propeller thrust ~ speed squared, speed ~ voltage: an assumption, no thrust curve is published)").range(0.0, 1.0),
    Variable::parameter(THRUST_REFERENCE_VOLTAGE, "thrust_reference_voltage", defaults::THRUST_REFERENCE_VOLTAGE,
        "Voltage at which the nonlinear thrust map equals the linear one, g(+-V_ref) = +-V_ref: the K gains of eqs. (6)-(7) are read as secant gains there. Default 18 V, the motors' nominal voltage (Quanser Aero 2 manual, Table 2)")
        .unit("V").min(0.0),
    Variable::parameter(COULOMB_PITCH, "coulomb_pitch", 0.0,
        "Coulomb friction of the pitch axis as an angular acceleration F_cp: dx3/dt gets -F_cp tanh(x3/coulomb_smoothing_velocity); 0 = off. No figure is published for the Aero: a study parameter (build/calibrate.sh fits it to the l = 0 hardware row of Table I)")
        .unit("rad/s2").min(0.0),
    Variable::parameter(COULOMB_YAW, "coulomb_yaw", 0.0,
        "Coulomb friction of the yaw axis as an angular acceleration F_cy: dx4/dt gets -F_cy tanh(x4/coulomb_smoothing_velocity); 0 = off")
        .unit("rad/s2").min(0.0),
    Variable::parameter(COULOMB_SMOOTHING_VELOCITY, "coulomb_smoothing_velocity", defaults::COULOMB_SMOOTHING_VELOCITY,
        "omega_s of the smoothed Coulomb friction F tanh(omega/omega_s), which replaces sign(omega) so that the ODE stays smooth for the solvers (slope F/omega_s at rest). Default 0.01 rad/s, an assumption")
        .unit("rad/s").min(0.0),
];

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "Helicopter2DOF",
    description: "Quanser Aero 2-DOF helicopter: nonlinear pitch/yaw dynamics, eqs. (1)-(7)",
    variables: &VARIABLES,
    documentation: include_str!("helicopter.html"),
    states: &STATES,
    derivatives: &DER,
    event_indicators: 0,
    directional_derivatives: true,
    clock: None,
    // The paper's experiment: 50 s, the 1 ms communication step of its simulation.
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 50.0, step_size: 1e-3 },
    reference: Some(crate::PAPER),
    units: crate::UNITS,
    ..ModelInfo::DEFAULT
};

/// The plant's coefficients θ1, θ2 (eq. 5) and β (eqs. 6–7), and the hardware-like effects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub theta1: [f64; 3],
    pub theta2: [f64; 2],
    pub beta: [[f64; 2]; 2],
    pub phi2_printed: bool,
    pub effects: Effects,
}

/// Hardware-like effects beyond eqs. (1)–(7). Each is off at its default, and with
/// all of them off the plant is the paper's.
///
/// * Motor lag: the thrust of motor k follows its voltage u_k through dv_k/dt = (u_k − v_k)/T_k;
///   v_k replaces u_k in the thrust terms of eq. (3). T_k = 0 is "follows at once": the state
///   v_k is then not used (its derivative is 0) and the thrust takes u_k. A separate switch per
///   motor rather than a tiny T, because a tiny T makes the ODE stiff for nothing.
/// * Thrust map: each voltage w that drives a thrust term enters as
///   g(w) = (1 − ε) w + ε w|w|/V_ref. Static propeller thrust goes with the square of its speed
///   and a DC motor's steady speed with its voltage, so ε = 1 is thrust ∝ w|w| (signed, the
///   Aero's propellers turn both ways); g(±V_ref) = ±V_ref keeps the gains of eqs. (6)–(7)
///   right at V_ref, and g is monotone for ε ∈ [0, 1].
/// * Coulomb friction as accelerations: −F_c tanh(ω/ω_s) is added to dx3/dt and dx4/dt.
///   tanh instead of sign keeps the right-hand side smooth (a sign would make every solver
///   chatter at ω = 0); the price is a slope F_c/ω_s at rest, which the substep choice sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effects {
    pub motor_time_constant: [f64; 2],
    pub thrust_nonlinearity: f64,
    pub thrust_reference_voltage: f64,
    /// F_c of pitch and yaw [rad/s²].
    pub coulomb: [f64; 2],
    pub coulomb_smoothing_velocity: f64,
}

impl Effects {
    /// Every effect off: the paper's plant.
    pub const OFF: Effects = Effects {
        motor_time_constant: [0.0; 2],
        thrust_nonlinearity: 0.0,
        thrust_reference_voltage: defaults::THRUST_REFERENCE_VOLTAGE,
        coulomb: [0.0; 2],
        coulomb_smoothing_velocity: defaults::COULOMB_SMOOTHING_VELOCITY,
    };

    /// Does any effect change the equations? (The reference and smoothing values alone do not.)
    pub fn any(&self) -> bool {
        self.motor_time_constant != [0.0; 2] || self.thrust_nonlinearity != 0.0 || self.coulomb != [0.0; 2]
    }

    fn lagged(&self, k: usize) -> bool {
        self.motor_time_constant[k] > 0.0
    }

    /// The voltage that drives motor k's thrust: its lag's state, or u_k without a lag.
    #[inline(always)]
    fn driving(&self, k: usize, u: f64, v: f64) -> f64 {
        if self.lagged(k) { v } else { u }
    }

    /// dv_k/dt of the lag; 0 for a motor without one, whose state is not used.
    #[inline(always)]
    fn lag_rate(&self, k: usize, u: f64, v: f64) -> f64 {
        if self.lagged(k) { (u - v) / self.motor_time_constant[k] } else { 0.0 }
    }

    /// The thrust map g(w) = (1 − ε) w + ε w|w|/V_ref.
    #[inline(always)]
    pub fn thrust_voltage(&self, w: f64) -> f64 {
        let e = self.thrust_nonlinearity;
        (1.0 - e) * w + e * w * w.abs() / self.thrust_reference_voltage
    }

    /// g'(w) = (1 − ε) + 2ε|w|/V_ref.
    pub fn thrust_slope(&self, w: f64) -> f64 {
        let e = self.thrust_nonlinearity;
        (1.0 - e) + 2.0 * e * w.abs() / self.thrust_reference_voltage
    }

    /// The friction accelerations −F_c tanh(ω/ω_s) of pitch and yaw at rates ω = [x3, x4].
    #[inline(always)]
    fn friction(&self, rates: [f64; 2]) -> [f64; 2] {
        let ws = self.coulomb_smoothing_velocity;
        [0, 1].map(|k| if self.coulomb[k] == 0.0 { 0.0 } else { -self.coulomb[k] * libm::tanh(rates[k] / ws) })
    }

    /// d/dω of `friction`: −(F_c/ω_s)(1 − tanh²(ω/ω_s)).
    fn friction_slope(&self, rates: [f64; 2]) -> [f64; 2] {
        let ws = self.coulomb_smoothing_velocity;
        [0, 1].map(|k| {
            let t = libm::tanh(rates[k] / ws);
            -self.coulomb[k] / ws * (1.0 - t * t)
        })
    }
}

/// Regressors φ1, φ2 of eq. (4). `phi2_printed` selects the paper's printed x2·x4 instead of
/// the Coriolis term x3·x4 that the Euler–Lagrange derivation gives (yaw is cyclic, and only
/// x3·x4 has the units of θ2's row).
pub fn regressors(x: &[f64; 4], phi2_printed: bool) -> ([f64; 3], [f64; 2]) {
    regressors_at(x, libm::sincos(x[0]), phi2_printed)
}

/// `regressors` with (sin x1, cos x1) already known.
#[inline(always)]
pub(crate) fn regressors_at(x: &[f64; 4], (s, c): (f64, f64), phi2_printed: bool) -> ([f64; 3], [f64; 2]) {
    let coriolis = if phi2_printed { x[1] } else { x[2] };
    ([-x[2], -s, x[3] * x[3] * c * s], [-x[3], -coriolis * x[3] * c * s])
}

/// ∂φ1/∂x (3×4) and ∂φ2/∂x (2×4) of eq. (4), row k the gradient of φ_k: the plant's
/// Jacobian (eq. 3) and the controller's directional derivatives (eqs. 21, 22, 24, 25) are
/// built on them.
pub fn regressor_jacobian(x: &[f64; 4], phi2_printed: bool) -> ([[f64; 4]; 3], [[f64; 4]; 2]) {
    let (s, c) = libm::sincos(x[0]);
    let (cs, c2) = (c * s, c * c - s * s); // d(cos·sin)/dx1 = cos 2x1
    let dphi1 = [[0.0, 0.0, -1.0, 0.0], [-c, 0.0, 0.0, 0.0], [x[3] * x[3] * c2, 0.0, 0.0, 2.0 * x[3] * cs]];
    // φ2,2 = −k·x4·cos x1·sin x1 with k = x3 (Coriolis) or the printed x2.
    let (k, at) = if phi2_printed { (x[1], 1) } else { (x[2], 2) };
    let mut dphi22 = [-k * x[3] * c2, 0.0, 0.0, -k * cs];
    dphi22[at] = -x[3] * cs;
    (dphi1, [[0.0, 0.0, 0.0, -1.0], dphi22])
}

/// sin and cos of the pitch near a pitch where they are known. Within a step the stages move
/// the pitch by a few milliradians at most, and sin(x0 + d) = sin x0 cos d + cos x0 sin d with
/// short Taylor series of sin d, cos d is exact to rounding for |d| ≤ 2⁻⁷ (the first omitted
/// terms are below 1e-24 relative), at a fraction of the cost of another sincos. d = x − x0 is
/// exact (Sterbenz), so this is sin x itself, not of a nearby argument.
#[derive(Clone, Copy, Debug)]
struct PitchTrig {
    x0: f64,
    s0: f64,
    c0: f64,
}

impl PitchTrig {
    // Inlined: as a call its result came back through memory, on the step's critical path.
    #[inline(always)]
    fn new(x0: f64) -> Self {
        let (s0, c0) = libm::sincos(x0);
        PitchTrig { x0, s0, c0 }
    }

    #[inline(always)]
    fn at(&self, x: f64) -> (f64, f64) {
        let d = x - self.x0;
        if !(d.abs() <= 1.0 / 128.0) {
            return libm::sincos(x);
        }
        // Horner forms of the series, with the reciprocals as constants: no division.
        const S: [f64; 3] = [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0];
        const C: [f64; 4] = [0.5, 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0];
        let d2 = d * d;
        let sin_d = d * (1.0 - d2 * S[0] * (1.0 - d2 * S[1] * (1.0 - d2 * S[2])));
        let cos_d = 1.0 - d2 * C[0] * (1.0 - d2 * C[1] * (1.0 - d2 * C[2] * (1.0 - d2 * C[3])));
        (self.s0 * cos_d + self.c0 * sin_d, self.c0 * cos_d - self.s0 * sin_d)
    }
}

impl Coefficients {
    /// ∂f/∂x (4×4) and ∂f/∂w (4×2) of eq. (3) with (4), analytically, where w are the voltages
    /// in its thrust terms (the inputs, for the paper's plant).
    pub fn mechanical_jacobian(&self, x: &[f64; 4]) -> ([[f64; 4]; 4], [[f64; 2]; 4]) {
        let (dphi1, dphi2) = regressor_jacobian(x, self.phi2_printed);
        // Row j of ∂(φᵀθ)/∂x is θᵀ ∂φ/∂x_j.
        fn row<const K: usize>(theta: &[f64; K], dphi: &[[f64; 4]; K]) -> [f64; 4] {
            core::array::from_fn(|j| (0..K).map(|k| theta[k] * dphi[k][j]).sum())
        }
        let mut dx = [[0.0; 4]; 4];
        dx[0][2] = 1.0;
        dx[1][3] = 1.0;
        dx[2] = row(&self.theta1, &dphi1);
        dx[3] = row(&self.theta2, &dphi2);
        let b = self.beta;
        let dv = [[0.0; 2], [0.0; 2], [b[0][0], b[0][1]], [-b[1][0], b[1][1]]];
        (dx, dv)
    }

    /// ∂f/∂x (6×6, x = [x1..x4, v1, v2]) and ∂f/∂u (6×2) of `rhs`, with the effects.
    pub fn jacobian(&self, x: &[f64; 6], u: [f64; 2]) -> ([[f64; 6]; 6], [[f64; 2]; 6]) {
        let e = &self.effects;
        let (mx, mw) = self.mechanical_jacobian(&[x[0], x[1], x[2], x[3]]);
        let mut dx = [[0.0; 6]; 6];
        let mut du = [[0.0; 2]; 6];
        for i in 0..4 {
            dx[i][..4].copy_from_slice(&mx[i]);
        }
        let slope = e.friction_slope([x[2], x[3]]);
        dx[2][2] += slope[0];
        dx[3][3] += slope[1];
        for k in 0..2 {
            // The thrust terms through g(w_k), w_k = v_k with a lag, u_k without one.
            let w = e.driving(k, u[k], x[4 + k]);
            let dg = e.thrust_slope(w);
            for i in 2..4 {
                if e.lagged(k) { dx[i][4 + k] = mw[i][k] * dg } else { du[i][k] = mw[i][k] * dg }
            }
            if e.lagged(k) {
                let rate = 1.0 / e.motor_time_constant[k];
                dx[4 + k][4 + k] = -rate;
                du[4 + k][k] = rate;
            }
        }
        (dx, du)
    }

    /// Bounds of the absolute row sums of ∂f/∂x for the pitch and yaw rows of eq. (3), from
    /// the Jacobian's rows with |sin|, |cos|, |cos 2x1| ≤ 1 and |sin·cos| ≤ 1/2.
    #[inline(always)]
    fn mechanical_rows(&self, x: &[f64; 4]) -> (f64, f64) {
        let [t11, t12, t13] = self.theta1.map(f64::abs);
        let [t21, t22] = self.theta2.map(f64::abs);
        let (w, coriolis) = (x[3].abs(), if self.phi2_printed { x[1] } else { x[2] }.abs());
        let pitch_row = t12 + t13 * w * w + t11 + t13 * w;
        let yaw_row = t22 * coriolis * w + 0.5 * t22 * w + t21 + 0.5 * t22 * coriolis;
        (pitch_row, yaw_row)
    }

    /// A bound of ‖∂f/∂x‖∞ near x: what the integrator's error estimate needs, without the
    /// trigonometry.
    pub fn lipschitz(&self, x: &[f64; 4]) -> f64 {
        let (pitch_row, yaw_row) = self.mechanical_rows(x);
        // Plain comparisons, not `f64::max` and its NaN rule, which cost the step a compare and
        // a blend each. A NaN cannot get here: the rates and the pitch that these rows depend
        // on enter the slope, and the solver refuses a non-finite slope first.
        let larger = if pitch_row > yaw_row { pitch_row } else { yaw_row };
        if larger > 1.0 { larger } else { 1.0 }
    }

    /// `lipschitz` over x = [x1..x4, v1, v2] with the effects, the inputs u held: friction adds
    /// its largest slope F_c/ω_s to its axis's row; a lagged motor adds |β|·g' to both rows
    /// (its voltage is a state) and 1/T_k as its own row. Over a step v_k moves monotonically
    /// from v_k towards u_k, so g' is bounded at max(|v_k|, |u_k|).
    pub fn lipschitz_with_effects(&self, x: &[f64; 6], u: [f64; 2]) -> f64 {
        let e = &self.effects;
        let (mut pitch_row, mut yaw_row) = self.mechanical_rows(&[x[0], x[1], x[2], x[3]]);
        pitch_row += e.coulomb[0] / e.coulomb_smoothing_velocity;
        yaw_row += e.coulomb[1] / e.coulomb_smoothing_velocity;
        let mut motor_rows: f64 = 0.0;
        for k in 0..2 {
            if e.lagged(k) {
                let dg = e.thrust_slope(x[4 + k].abs().max(u[k].abs()));
                pitch_row += self.beta[0][k].abs() * dg;
                yaw_row += self.beta[1][k].abs() * dg;
                motor_rows = motor_rows.max(1.0 / e.motor_time_constant[k]);
            }
        }
        pitch_row.max(yaw_row).max(motor_rows).max(1.0)
    }

    /// dx/dt of eq. (3) for applied voltages v, the paper's plant (no effects).
    pub fn mechanical_rhs(&self, x: &[f64; 4], v: [f64; 2]) -> [f64; 4] {
        self.rhs_at(x, self.input_terms(v), libm::sincos(x[0]))
    }

    /// dx/dt over x = [x1..x4, v1, v2] for applied voltages u, with the effects.
    pub fn rhs(&self, x: &[f64; 6], u: [f64; 2]) -> [f64; 6] {
        self.rhs_with_effects_at(x, u, libm::sincos(x[0]))
    }

    /// β1·v and β2·v of eq. (3) (rows of eqs. 6–7, β2 = [−β2,1, β2,2]): constant while the
    /// inputs are held, so the paper's plant computes them once per step, not per stage.
    #[inline(always)]
    fn input_terms(&self, v: [f64; 2]) -> [f64; 2] {
        let b = self.beta;
        [b[0][0] * v[0] + b[0][1] * v[1], -b[1][0] * v[0] + b[1][1] * v[1]]
    }

    /// `rhs` of eq. (3) with the input terms and (sin x1, cos x1) already known. Inlined into
    /// the integrator's stages.
    #[inline(always)]
    fn rhs_at(&self, x: &[f64; 4], input_terms: [f64; 2], trig: (f64, f64)) -> [f64; 4] {
        let ([p0, p1, p2], [q0, q1]) = regressors_at(x, trig, self.phi2_printed);
        let ([t11, t12, t13], [t21, t22]) = (self.theta1, self.theta2);
        [x[2], x[3], p0 * t11 + p1 * t12 + p2 * t13 + input_terms[0], q0 * t21 + q1 * t22 + input_terms[1]]
    }

    /// Eq. (3) with the effects: the thrust terms take g of the driving voltages (the lags'
    /// states, which change within a step, so the input terms are computed per stage), the
    /// friction accelerations are added to the rates' rows, and the lags' own rows follow.
    #[inline(always)]
    fn rhs_with_effects_at(&self, x: &[f64; 6], u: [f64; 2], trig: (f64, f64)) -> [f64; 6] {
        let e = &self.effects;
        let thrust = [0, 1].map(|k| e.thrust_voltage(e.driving(k, u[k], x[4 + k])));
        let [d1, d2, d3, d4] = self.rhs_at(&[x[0], x[1], x[2], x[3]], self.input_terms(thrust), trig);
        let [fp, fy] = e.friction([x[2], x[3]]);
        [d1, d2, d3 + fp, d4 + fy, e.lag_rate(0, u[0], x[4]), e.lag_rate(1, u[1], x[5])]
    }
}

/// The right-hand side of eq. (3) over one step, the inputs held, with (sin x1, cos x1) given:
/// the paper's plant (`PaperRhs`, 4 states) or the plant with effects (`EffectsRhs`, 6).
trait StepRhs<const K: usize> {
    fn at(&self, x: &[f64; K], trig: (f64, f64)) -> [f64; K];
    fn lipschitz(&self, x: &[f64; K]) -> f64;
}

/// The paper's plant: the input terms are constant over a step, computed once.
struct PaperRhs<'a> {
    coeffs: &'a Coefficients,
    input_terms: [f64; 2],
}

impl StepRhs<4> for PaperRhs<'_> {
    #[inline(always)]
    fn at(&self, x: &[f64; 4], trig: (f64, f64)) -> [f64; 4] {
        self.coeffs.rhs_at(x, self.input_terms, trig)
    }
    #[inline(always)]
    fn lipschitz(&self, x: &[f64; 4]) -> f64 {
        self.coeffs.lipschitz(x)
    }
}

/// With the effects: the lags make the thrust terms state-dependent, every stage computes them.
struct EffectsRhs<'a> {
    coeffs: &'a Coefficients,
    u: [f64; 2],
}

impl StepRhs<6> for EffectsRhs<'_> {
    #[inline(always)]
    fn at(&self, x: &[f64; 6], trig: (f64, f64)) -> [f64; 6] {
        self.coeffs.rhs_with_effects_at(x, self.u, trig)
    }
    #[inline(always)]
    fn lipschitz(&self, x: &[f64; 6]) -> f64 {
        self.coeffs.lipschitz_with_effects(x, self.u)
    }
}

/// The solver's field over one step: the stages' sin/cos of the pitch follow from the first
/// pitch's, one sincos per step.
struct Stages<'a, R> {
    rhs: &'a R,
    pitch: PitchTrig,
}

impl<const K: usize, R: StepRhs<K>> solver::Field<K> for Stages<'_, R> {
    #[inline(always)]
    fn f(&self, x: &[f64; K]) -> [f64; K] {
        self.rhs.at(x, self.pitch.at(x[0]))
    }
    #[inline(always)]
    fn lipschitz(&self, x: &[f64; K]) -> f64 {
        self.rhs.lipschitz(x)
    }
}

/// One step of `do_step` over the states `states` of the value array `v`. Generic in the
/// state count so that the paper's plant (4 states) and the plant with effects (6) share it,
/// each compiled on its own.
#[inline(always)]
fn advance<const K: usize>(v: &mut [f64; N], h: f64, states: [u32; K], rhs: &impl StepRhs<K>) -> Result<(), StepFailure> {
    let tol = Tolerance { rtol: v[SOLVER_TOLERANCE as usize], max_substeps: 1_000_000 };
    let mut x = states.map(|vr| v[vr as usize]);
    let pitch = PitchTrig::new(x[0]);
    let slope = rhs.at(&x, (pitch.s0, pitch.c0));
    // The right-hand side does not depend on time and the inputs are held, so the step is
    // integrated over exactly h in its own time. Not over (t + h) - t: that span is off by up
    // to ulp(t)/2 in every step, which over 20 s of 1 ms steps put 1e-12 rad into the yaw.
    solver::integrate(&Stages { rhs, pitch }, h, &mut x, slope, tol)
        .map_err(|e| StepFailure(format!("plant integration failed: {e}")))?;
    for (vr, value) in states.into_iter().zip(x) {
        v[vr as usize] = value;
    }
    Ok(())
}

pub struct Helicopter {
    /// Indexed by value reference; an array, so that constant references need no bounds check.
    v: [f64; N],
    /// θ, β and the φ2 form, derived from the parameters in `update_parameters`.
    coeffs: Coefficients,
    /// `coeffs.effects.any()`, decided once per parameter change, not per step.
    effects_on: bool,
    /// Step with the AVX builds `paper_step_avx`, `effects_step_avx` (`cpu::avx`, decided once
    /// per instance; not FMU state). Always false off x86-64, where no such build exists.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    avx: bool,
}

impl Helicopter {
    pub fn new() -> Self {
        // Calculated parameters are derived when the instance first refreshes.
        Helicopter {
            v: INFO.start_values().try_into().expect("one value per variable"),
            coeffs: Coefficients { theta1: [0.0; 3], theta2: [0.0; 2], beta: [[0.0; 2]; 2], phi2_printed: false, effects: Effects::OFF },
            effects_on: false,
            avx: crate::cpu::avx(),
        }
    }

    fn r(&self, vr: u32) -> f64 {
        self.v[vr as usize]
    }

    /// The coefficients as of the last refresh of the parameters.
    pub fn coefficients(&self) -> Coefficients {
        self.coeffs
    }

    fn derive_coefficients(&self) -> Coefficients {
        let r = |vr| self.r(vr);
        Coefficients {
            theta1: THETA1.map(r),
            theta2: THETA2.map(r),
            beta: [[r(BETA11), r(BETA12)], [r(BETA21), r(BETA22)]],
            phi2_printed: r(PHI2_PRINTED) != 0.0,
            effects: Effects {
                motor_time_constant: MOTOR_TIME_CONSTANT.map(r),
                thrust_nonlinearity: r(THRUST_NONLINEARITY),
                thrust_reference_voltage: r(THRUST_REFERENCE_VOLTAGE),
                coulomb: [r(COULOMB_PITCH), r(COULOMB_YAW)],
                coulomb_smoothing_velocity: r(COULOMB_SMOOTHING_VELOCITY),
            },
        }
    }

    /// `do_step` with any effect on, over all six states. Out of line, so that the paper's
    /// path in `do_step` compiles as it did before the effects: with this path inlined and
    /// `any()` tested per step, the paper's step took 33 more instructions (callgrind, release
    /// build), out of line and with the flag 2.
    #[inline(never)]
    fn step_with_effects(&mut self, h: f64) -> Result<(), StepFailure> {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` is set only where the processor and the OS support AVX.
            return unsafe { self.effects_step_avx(h) };
        }
        self.effects_step(h)
    }

    #[inline(always)]
    fn effects_step(&mut self, h: f64) -> Result<(), StepFailure> {
        let u = self.inputs();
        advance(&mut self.v, h, STATES, &EffectsRhs { coeffs: &self.coeffs, u })
    }

    /// `effects_step` compiled for AVX, to the same bits, as `paper_step_avx` is.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn effects_step_avx(&mut self, h: f64) -> Result<(), StepFailure> {
        self.effects_step(h)
    }

    /// The paper's plant: four states, the input terms once per step.
    #[inline(always)]
    fn paper_step(&mut self, h: f64) -> Result<(), StepFailure> {
        let input_terms = self.coeffs.input_terms([self.r(U1), self.r(U2)]);
        advance(&mut self.v, h, MECHANICAL_STATES, &PaperRhs { coeffs: &self.coeffs, input_terms })
    }

    /// `paper_step` compiled for AVX, to the same bits: the SSE2 build spends about a third of
    /// the step's instructions on register copies that the three-operand forms do without
    /// (docs/performance.md has the measurements).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn paper_step_avx(&mut self, h: f64) -> Result<(), StepFailure> {
        self.paper_step(h)
    }

    fn mechanical_state(&self) -> [f64; 4] {
        MECHANICAL_STATES.map(|vr| self.r(vr))
    }

    fn state(&self) -> [f64; 6] {
        STATES.map(|vr| self.r(vr))
    }

    fn inputs(&self) -> [f64; 2] {
        [self.r(U1), self.r(U2)]
    }
}

impl Default for Helicopter {
    fn default() -> Self {
        Self::new()
    }
}

impl Model for Helicopter {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Helicopter::new()
    }

    fn values(&self) -> &[f64] {
        &self.v
    }
    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.v
    }

    fn validate(&self) -> Result<(), String> {
        for (vr, name) in [(M, "m"), (I_Y, "I_y"), (G, "g")] {
            if self.r(vr) <= 0.0 {
                return Err(format!("{name} must be positive, is {}", self.r(vr)));
            }
        }
        // The other bounds are the declared ranges (min/max), which the instance enforces.
        if self.r(I_P) + self.r(M) * self.r(L_CM).powi(2) <= 0.0 {
            return Err("I_p + m*l_cm^2 must be positive".into());
        }
        for (vr, name) in [(THRUST_REFERENCE_VOLTAGE, "thrust_reference_voltage"), (COULOMB_SMOOTHING_VELOCITY, "coulomb_smoothing_velocity")] {
            if self.r(vr) <= 0.0 {
                return Err(format!("{name} must be positive, is {}", self.r(vr)));
            }
        }
        Ok(())
    }

    fn update_parameters(&mut self) {
        let (m, g, l) = (self.r(M), self.r(G), self.r(L_CM));
        let jp = self.r(I_P) + m * l * l; // pitch inertia about the pivot, denominators of (5), (6)
        let iy = self.r(I_Y);
        let calc = [
            (THETA1[0], self.r(D_VP) / jp),    // (5)
            (THETA1[1], m * g * l / jp),       // (5)
            (THETA1[2], m * l * l / jp),       // (5)
            (THETA2[0], self.r(D_VY) / iy),    // (5)
            (THETA2[1], 2.0 * m * l * l / iy), // (5)
            (BETA11, self.r(K_PP) / jp),       // (6)
            (BETA12, self.r(K_PY) / jp),       // (6)
            (BETA21, self.r(K_YP) / iy),       // (7)
            (BETA22, self.r(K_YY) / iy),       // (7)
        ];
        for (vr, value) in calc {
            self.v[vr as usize] = value;
        }
        self.coeffs = self.derive_coefficients();
        self.effects_on = self.coeffs.effects.any();
    }

    /// The outputs are the states themselves: nothing to compute.
    fn update_outputs(&mut self, _t: f64) {}

    fn update_derivatives(&mut self, _t: f64) {
        // With every effect off, exactly the paper's arithmetic (no ±0 from switched-off terms)
        // and the motor states at rest.
        let dx = if self.effects_on {
            self.coeffs.rhs(&self.state(), self.inputs())
        } else {
            let [a, b, c, d] = self.coeffs.mechanical_rhs(&self.mechanical_state(), self.inputs());
            [a, b, c, d, 0.0, 0.0]
        };
        for (vr, d) in DER.into_iter().zip(dx) {
            self.v[vr as usize] = d;
        }
    }

    fn partial(&self, unknown: u32, known: u32) -> Option<f64> {
        let row = DER.iter().position(|&d| d == unknown);
        let out = STATES.iter().position(|&s| s == unknown);
        let state = STATES.iter().position(|&s| s == known);
        let input = [U1, U2].iter().position(|&u| u == known);
        if let Some(i) = out {
            // Outputs are the states themselves.
            return match (state, input) {
                (Some(j), _) => Some((i == j) as u8 as f64),
                (None, Some(_)) => Some(0.0),
                _ => None,
            };
        }
        let i = row?;
        let (dx, du) = self.coefficients().jacobian(&self.state(), self.inputs());
        match (state, input) {
            (Some(j), _) => Some(dx[i][j]),
            (None, Some(j)) => Some(du[i][j]),
            _ => None,
        }
    }

    fn exit_initialization(&mut self, _t: f64) {}

    fn do_step(&mut self, _t: f64, h: f64) -> Result<(), StepFailure> {
        if self.effects_on {
            return self.step_with_effects(h);
        }
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` is set only where the processor and the OS support AVX.
            return unsafe { self.paper_step_avx(h) };
        }
        self.paper_step(h)
    }

    /// Everything of the plant is in its value array: the integrator carries nothing from one
    /// step to the next.
    fn save_hidden(&self, _out: &mut Vec<f64>) {}

    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String> {
        if hidden.is_empty() { Ok(()) } else { Err(format!("expected no hidden values, got {}", hidden.len())) }
    }

    fn restore_hidden(&mut self, _hidden: &[f64]) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_reproduce_the_papers_initial_estimates() {
        let mut h = Helicopter::new();
        h.update_parameters();
        let c = h.coefficients();
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * b.abs();
        for (a, b) in c.theta1.iter().zip([0.322, 1.8436, 0.0007]) {
            assert!(close(*a, b), "{a} vs {b}");
        }
        for (a, b) in c.theta2.iter().zip([0.4374, 0.0014]) {
            assert!(close(*a, b), "{a} vs {b}");
        }
        for (a, b) in [c.beta[0][0], c.beta[0][1], c.beta[1][0], c.beta[1][1]].iter().zip([0.0506, 0.0506, 0.0645, 0.081]) {
            assert!(close(*a, b), "{a} vs {b}");
        }
    }

    #[test]
    fn issue_values_of_the_physical_defaults() {
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(defaults::L_CM, 3.7247776e-3) < 1e-7);
        assert!(rel(defaults::I_P, 0.021192506) < 1e-7);
        assert!(rel(defaults::I_Y, 0.021207351) < 1e-7);
        assert!(rel(defaults::D_VP, 6.8287672e-3) < 1e-7);
        assert!(rel(defaults::D_VY, 9.2760955e-3) < 1e-7);
        assert!(rel(defaults::K_PP, 1.0730920e-3) < 1e-7);
        assert!(rel(defaults::K_YP, 1.3678742e-3) < 1e-7);
        assert!(rel(defaults::K_YY, 1.7177955e-3) < 1e-7);
    }

    #[test]
    fn level_spin_decays_as_the_closed_form() {
        // At pitch 0 with no voltage, eq. (3) leaves dx4/dt = -θ2,1 x4: an exact exponential,
        // with ψ(t) = (1 - e^(-θ2,1 t)) / θ2,1 and the pitch at rest.
        let mut h = Helicopter::new();
        h.v[YAW_RATE as usize] = 1.0;
        h.update_parameters();
        h.exit_initialization(0.0);
        for k in 0..4 {
            h.update_outputs(k as f64 * 0.25);
            h.do_step(k as f64 * 0.25, 0.25).unwrap();
        }
        let a = h.r(THETA2[0]);
        let [pitch, yaw, pitch_rate, yaw_rate] = h.mechanical_state();
        assert_eq!([pitch, pitch_rate], [0.0, 0.0]);
        assert!((yaw_rate - (-a).exp()).abs() < 1e-10, "{yaw_rate}");
        assert!((yaw - (1.0 - (-a).exp()) / a).abs() < 1e-10, "{yaw}");
    }

    /// The AVX builds of the step (`paper_step_avx`, `effects_step_avx`) compute the baseline
    /// build's bits: 20 s of the open-loop inputs of the accuracy tests (8 + 4 sin 0.5t,
    /// 6 + 3 cos 0.3t V, held per step) at 1 and 10 ms, and at 100 ms, where the solver takes
    /// substeps; the paper's plant, and the plant with every effect on.
    #[test]
    #[cfg_attr(not(avx_where_built), ignore = "built on a processor without AVX: the baseline step is the only one there")]
    fn the_avx_step_has_the_baseline_bits() {
        // Built with AVX, run without: what the test checks does not exist here.
        assert!(crate::cpu::avx(), "this processor has no AVX, the one that built the test had: run it where it was built");
        let effects = [(MOTOR_TIME_CONSTANT[0], 0.02), (MOTOR_TIME_CONSTANT[1], 0.03), (THRUST_NONLINEARITY, 0.3), (COULOMB_PITCH, 0.5), (COULOMB_YAW, 0.2)];
        for (h, with_effects) in [1e-3f64, 1e-2, 1e-1].into_iter().flat_map(|h| [(h, false), (h, true)]) {
            let mut plants = [true, false].map(|avx| {
                let mut p = Helicopter::new();
                p.avx = avx;
                p.v[PITCH as usize] = 0.3;
                for (vr, value) in effects.iter().filter(|_| with_effects) {
                    p.v[*vr as usize] = *value;
                }
                p.update_parameters();
                assert_eq!(p.effects_on, with_effects);
                p.exit_initialization(0.0);
                p
            });
            for k in 0..(20.0 / h).round() as usize {
                let t = k as f64 * h;
                for p in &mut plants {
                    p.v[U1 as usize] = 8.0 + 4.0 * (0.5 * t).sin();
                    p.v[U2 as usize] = 6.0 + 3.0 * (0.3 * t).cos();
                    p.do_step(t, h).unwrap();
                }
                let [a, b] = &plants;
                assert_eq!(a.v.map(f64::to_bits), b.v.map(f64::to_bits), "h = {h}, effects {with_effects}, step {k}");
            }
            assert!(plants[0].r(YAW).abs() > 0.5, "the yaw moved: {}", plants[0].r(YAW));
        }
    }
}
