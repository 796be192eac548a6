//! `QuantizedAdaptiveController`: adaptive backstepping with uniformly quantized inputs,
//! eqs. (8)–(27) of the paper, with a box projection, a reference generator and the metrics of
//! eqs. (45)–(47).
//!
//! Co-simulation semantics (sampled data): at a communication point t_k the controller uses the
//! inputs x(t_k) and the reference r(t_k); its outputs q(u(t_k)) are held over [t_k, t_k + h]
//! and the estimates and the integrals advance over the step with those held values. With the
//! right-hand sides of (24)–(27) constant over the step, the projected flow is exactly
//! clamp(θ̂ + h·τ) on the box, so no integrator is needed.
//!
//! Directional derivatives (`Model::partial`) are eqs. (9)–(27) differentiated by hand on the
//! branches the model evaluates; `Controller::column` states the choices at the quantizer's
//! jumps, the projection's bounds and per mode, controller.html documents them.

use fmu_core::model::{DefaultExperiment, Drive, EventUpdate, Model, ModelInfo, SampleClock, SampleSchedule, StepFailure};
use crate::helicopter::{regressor_jacobian, regressors, regressors_at};
use fmu_core::variables::{Causality, Variable};
use core::f64::consts::PI;

pub const PITCH: u32 = 0;
pub const YAW: u32 = 1;
pub const PITCH_RATE: u32 = 2;
pub const YAW_RATE: u32 = 3;
/// External reference inputs: value, first and second derivative, pitch then yaw.
pub const REF_EXT: [u32; 6] = [4, 5, 6, 7, 8, 9];
pub const U: [u32; 2] = [10, 11];
pub const U_UNQUANTIZED: [u32; 2] = [12, 13];
pub const D: [u32; 2] = [14, 15];
pub const Z: [u32; 4] = [16, 17, 18, 19];
pub const Z_NORM: u32 = 20;
pub const MU: u32 = 21;
/// The nine estimates in the order θ̂1 (3), θ̂2 (2), β̂1 (2), β̂2 (2).
pub const HAT: [u32; 9] = [22, 23, 24, 25, 26, 27, 28, 29, 30];
pub const DET_B_HAT: u32 = 31;
/// Reference outputs: value, first and second derivative, pitch then yaw.
pub const REF: [u32; 6] = [32, 33, 34, 35, 36, 37];
pub const Z_TRACK: u32 = 38;
pub const U_TOTAL: u32 = 39;
pub const C: [u32; 4] = [40, 41, 42, 43];
/// Diagonals of Γ1 (3), Γ2 (2), Γ3 (2), Γ4 (2), in the order of `HAT`.
pub const GAMMA: [u32; 9] = [44, 45, 46, 47, 48, 49, 50, 51, 52];
pub const L: [u32; 2] = [53, 54];
pub const U0: [u32; 2] = [55, 56];
pub const LAMBDA: u32 = 57;
/// Amplitude, frequency, offset of the pitch then the yaw reference.
pub const REF_GEN: [u32; 6] = [58, 59, 60, 61, 62, 63];
pub const EXTERNAL_REFERENCE: u32 = 64;
pub const PHI2_PRINTED: u32 = 65;
pub const HAT0: [u32; 9] = [66, 67, 68, 69, 70, 71, 72, 73, 74];
pub const HAT_MIN: [u32; 9] = [75, 76, 77, 78, 79, 80, 81, 82, 83];
pub const HAT_MAX: [u32; 9] = [84, 85, 86, 87, 88, 89, 90, 91, 92];
pub const DET_B_MIN: u32 = 93;
pub const SAMPLE_PERIOD: u32 = 94;
/// The sample clock (FMI 3.0 only), outside the variable table.
pub const SAMPLE_CLOCK: u32 = 1000;
pub const HYSTERESIS: u32 = 95;
pub const MAX_EVENT_RATE: u32 = 96;
/// Continuous states (Model Exchange): the nine estimates and the two integrals.
pub const STATES: [u32; 11] = [22, 23, 24, 25, 26, 27, 28, 29, 30, Z_TRACK, U_TOTAL];
/// Their derivatives, in the same order.
pub const DER: [u32; 11] = [97, 98, 99, 100, 101, 102, 103, 104, 105, 106, 107];

/// Initial estimates of Section IV; β̂2(0) is the row vector [−β̂2,1, β̂2,2] of eq. (23).
pub const HAT0_DEFAULT: [f64; 9] = [0.322, 1.8436, 0.0007, 0.4374, 0.0014, 0.0506, 0.0506, -0.0645, 0.0810];

/// Default projection box: 0.1x to 10x of the initial estimate, sign-aware.
const fn lower(x: f64) -> f64 {
    if x > 0.0 { 0.1 * x } else { 10.0 * x }
}
const fn upper(x: f64) -> f64 {
    if x > 0.0 { 10.0 * x } else { 0.1 * x }
}

const MEASURED: [u32; 4] = [PITCH, YAW, PITCH_RATE, YAW_RATE];
const Z_NORM_INPUTS: &[u32] = &[0, 1, 2, 3, 4, 5, 7, 8];
const NONE: &[u32] = &[];
/// What u, q(u) and the estimates' rates depend on (in Model Exchange: every input and the
/// estimate states).
const INPUTS_AND_ESTIMATES: &[u32] = &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 22, 23, 24, 25, 26, 27, 28, 29, 30];
const DEG40: f64 = 40.0 * PI / 180.0;

macro_rules! estimate_vars {
    ($i:expr, $hat:literal, $hat0:literal, $min:literal, $max:literal, $gamma:literal, $sym:literal) => {
        [
            // A continuous state in Model Exchange, so it depends on itself.
            Variable::output(HAT[$i], $hat, concat!("Estimate ", $sym, " (eqs. 24-27, projected)")).depends_on(&[HAT[$i]]),
            Variable::parameter(HAT0[$i], $hat0, HAT0_DEFAULT[$i], concat!("Initial estimate ", $sym, "(0)")),
            Variable::parameter(HAT_MIN[$i], $min, lower(HAT0_DEFAULT[$i]), concat!("Lower projection bound of ", $sym)),
            Variable::parameter(HAT_MAX[$i], $max, upper(HAT0_DEFAULT[$i]), concat!("Upper projection bound of ", $sym)),
            Variable::parameter(GAMMA[$i], $gamma, if $i < 5 { 1.0 } else { 0.01 }, concat!("Adaptation gain for ", $sym, " (diagonal of Γ)")),
        ]
    };
}

/// Per-estimate variables, gathered so that the table below can be assembled in vr order.
const EST: [[Variable; 5]; 9] = [
    estimate_vars!(0, "theta1_hat_1", "theta1_hat0_1", "theta1_hat_min_1", "theta1_hat_max_1", "gamma1_1", "θ̂1,1"),
    estimate_vars!(1, "theta1_hat_2", "theta1_hat0_2", "theta1_hat_min_2", "theta1_hat_max_2", "gamma1_2", "θ̂1,2"),
    estimate_vars!(2, "theta1_hat_3", "theta1_hat0_3", "theta1_hat_min_3", "theta1_hat_max_3", "gamma1_3", "θ̂1,3"),
    estimate_vars!(3, "theta2_hat_1", "theta2_hat0_1", "theta2_hat_min_1", "theta2_hat_max_1", "gamma2_1", "θ̂2,1"),
    estimate_vars!(4, "theta2_hat_2", "theta2_hat0_2", "theta2_hat_min_2", "theta2_hat_max_2", "gamma2_2", "θ̂2,2"),
    estimate_vars!(5, "beta1_hat_1", "beta1_hat0_1", "beta1_hat_min_1", "beta1_hat_max_1", "gamma3_1", "β̂1,1"),
    estimate_vars!(6, "beta1_hat_2", "beta1_hat0_2", "beta1_hat_min_2", "beta1_hat_max_2", "gamma3_2", "β̂1,2"),
    estimate_vars!(7, "beta2_hat_1", "beta2_hat0_1", "beta2_hat_min_1", "beta2_hat_max_1", "gamma4_1", "-β̂2,1 (first element of β̂2, eq. 23)"),
    estimate_vars!(8, "beta2_hat_2", "beta2_hat0_2", "beta2_hat_min_2", "beta2_hat_max_2", "gamma4_2", "β̂2,2"),
];

const fn est(i: usize, k: usize) -> Variable {
    EST[i][k]
}

/// The number of variables; the value array has one slot per value reference.
pub const N: usize = 108;

pub static VARIABLES: [Variable; N] = [
    Variable::input(PITCH, "pitch", 0.0, "Measured pitch angle x1").unit("rad").display("deg"),
    Variable::input(YAW, "yaw", 0.0, "Measured yaw angle x2").unit("rad").display("deg"),
    Variable::input(PITCH_RATE, "pitch_rate", 0.0, "Measured pitch rate x3").unit("rad/s"),
    Variable::input(YAW_RATE, "yaw_rate", 0.0, "Measured yaw rate x4").unit("rad/s"),
    Variable::input(REF_EXT[0], "pitch_ref_ext", 0.0, "External pitch reference x_r1 (used if external_reference)").unit("rad").display("deg"),
    Variable::input(REF_EXT[1], "pitch_ref_ext_d1", 0.0, "Its first derivative").unit("rad/s"),
    Variable::input(REF_EXT[2], "pitch_ref_ext_d2", 0.0, "Its second derivative").unit("rad/s2"),
    Variable::input(REF_EXT[3], "yaw_ref_ext", 0.0, "External yaw reference x_r2 (used if external_reference)").unit("rad").display("deg"),
    Variable::input(REF_EXT[4], "yaw_ref_ext_d1", 0.0, "Its first derivative").unit("rad/s"),
    Variable::input(REF_EXT[5], "yaw_ref_ext_d2", 0.0, "Its second derivative").unit("rad/s2"),
    // The reference is either the *_ref_ext inputs or the internal generator A sin(2 pi f t) +
    // offset: whatever depends on it also depends on time (`and_time`).
    // q(u) changes only at events when l > 0; with l = 0 it is u itself, hence not "discrete".
    Variable::output(U[0], "u1", "Quantized main motor voltage q(u1), eq. (8); directional derivatives take dq/du = 0 for l1 > 0 (piecewise constant), 1 for l1 = 0").unit("V").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::output(U[1], "u2", "Quantized tail motor voltage q(u2), eq. (8); directional derivatives take dq/du = 0 for l2 > 0 (piecewise constant), 1 for l2 = 0").unit("V").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::output(U_UNQUANTIZED[0], "u1_unquantized", "Control law u1 before quantization, eq. (19)").unit("V").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::output(U_UNQUANTIZED[1], "u2_unquantized", "Control law u2 before quantization, eq. (19)").unit("V").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::output(D[0], "d1", "Quantization error d1 = q(u1) - u1, eq. (39)").unit("V").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::output(D[1], "d2", "Quantization error d2 = q(u2) - u2, eq. (39)").unit("V").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::output(Z[0], "z1", "Pitch tracking error z1 = x1 - x_r1, eq. (9)").unit("rad").display("deg").depends_on(&[0, 4]).and_time(),
    Variable::output(Z[1], "z2", "Yaw tracking error z2 = x2 - x_r2, eq. (10)").unit("rad").display("deg").depends_on(&[1, 7]).and_time(),
    Variable::output(Z[2], "z3", "z3 = x3 - alpha1 - dx_r1, eq. (11)").unit("rad/s").depends_on(&[0, 2, 4, 5]).and_time(),
    Variable::output(Z[3], "z4", "z4 = x4 - alpha2 - dx_r2, eq. (12)").unit("rad/s").depends_on(&[1, 3, 7, 8]).and_time(),
    Variable::output(Z_NORM, "z_norm", "Norm of the error vector ||z|| = ||(z1, z2, z3, z4)||").depends_on(Z_NORM_INPUTS).and_time(),
    Variable::output(MU, "mu", "Ultimate bound mu of Theorem 2, eq. (45), with |beta_i| delta read as ||(beta_i1 delta_1, beta_i2 delta_2)|| and beta = beta_hat(0)").discrete().depends_on(NONE),
    est(0, 0), est(1, 0), est(2, 0), est(3, 0), est(4, 0), est(5, 0), est(6, 0), est(7, 0), est(8, 0),
    Variable::output(DET_B_HAT, "det_B_hat", "Determinant of B_hat = [beta1_hat; beta2_hat], eq. (20)").depends_on(&[HAT[5], HAT[6], HAT[7], HAT[8]]),
    Variable::output(REF[0], "pitch_ref", "Pitch reference x_r1").unit("rad").display("deg").depends_on(&[4]).and_time(),
    Variable::output(REF[1], "pitch_ref_d1", "First derivative of the pitch reference").unit("rad/s").depends_on(&[5]).and_time(),
    Variable::output(REF[2], "pitch_ref_d2", "Second derivative of the pitch reference").unit("rad/s2").depends_on(&[6]).and_time(),
    Variable::output(REF[3], "yaw_ref", "Yaw reference x_r2").unit("rad").display("deg").depends_on(&[7]).and_time(),
    Variable::output(REF[4], "yaw_ref_d1", "First derivative of the yaw reference").unit("rad/s").depends_on(&[8]).and_time(),
    Variable::output(REF[5], "yaw_ref_d2", "Second derivative of the yaw reference").unit("rad/s2").depends_on(&[9]).and_time(),
    Variable::output(Z_TRACK, "z_track", "Total tracking error, integral of z1^2 + z2^2, eq. (46)").unit("rad2.s").depends_on(&[Z_TRACK]),
    Variable::output(U_TOTAL, "u_total", "Total voltage use, integral of q(u1)^2 + q(u2)^2 (applied voltages), eq. (47)").unit("V2.s").depends_on(&[U_TOTAL]),
    Variable::parameter(C[0], "c1", 6.0, "Design gain c1 of the virtual control alpha1, eq. (13)").unit("1/s").min(0.0),
    Variable::parameter(C[1], "c2", 6.0, "Design gain c2 of the virtual control alpha2, eq. (14)").unit("1/s").min(0.0),
    Variable::parameter(C[2], "c3", 3.0, "Design gain c3, eq. (21)").unit("1/s").min(0.0),
    Variable::parameter(C[3], "c4", 3.0, "Design gain c4, eq. (22)").unit("1/s").min(0.0),
    est(0, 4), est(1, 4), est(2, 4), est(3, 4), est(4, 4), est(5, 4), est(6, 4), est(7, 4), est(8, 4),
    Variable::parameter(L[0], "l1", 0.0, "Quantization interval l1 of input 1, eq. (8); 0 = no quantization").unit("V").min(0.0),
    Variable::parameter(L[1], "l2", 0.0, "Quantization interval l2 of input 2, eq. (8); 0 = no quantization").unit("V").min(0.0),
    Variable::parameter(U0[0], "u10", 0.0, "u_{1,0} of eq. (8): q(u1) = 0 for |u1| < u_{1,0} + l1/2; must exceed -l1/2").unit("V"),
    Variable::parameter(U0[1], "u20", 0.0, "u_{2,0} of eq. (8): q(u2) = 0 for |u2| < u_{2,0} + l2/2; must exceed -l2/2").unit("V"),
    Variable::parameter(LAMBDA, "lambda", 0.999, "lambda of eq. (44)-(45), 0 < lambda < 1").range(0.0, 1.0),
    Variable::parameter(REF_GEN[0], "pitch_ref_amplitude", DEG40, "Amplitude of the internal pitch reference A sin(2 pi f t) + offset").unit("rad").display("deg"),
    Variable::parameter(REF_GEN[1], "pitch_ref_frequency", 0.05, "Frequency of the internal pitch reference").unit("Hz").min(0.0),
    Variable::parameter(REF_GEN[2], "pitch_ref_offset", 0.0, "Offset of the internal pitch reference").unit("rad").display("deg"),
    Variable::parameter(REF_GEN[3], "yaw_ref_amplitude", 0.0, "Amplitude of the internal yaw reference A sin(2 pi f t) + offset").unit("rad").display("deg"),
    Variable::parameter(REF_GEN[4], "yaw_ref_frequency", 0.05, "Frequency of the internal yaw reference").unit("Hz").min(0.0),
    Variable::parameter(REF_GEN[5], "yaw_ref_offset", 0.0, "Offset of the internal yaw reference").unit("rad").display("deg"),
    Variable::flag(EXTERNAL_REFERENCE, "external_reference", false, "true: take the reference and its derivatives from the *_ref_ext inputs; false: internal sine generator"),
    Variable::flag(PHI2_PRINTED, "phi2_printed", false, "false: Coriolis term x3*x4 in phi2 (eq. 4, Euler-Lagrange); true: the paper's printed x2*x4"),
    est(0, 1), est(1, 1), est(2, 1), est(3, 1), est(4, 1), est(5, 1), est(6, 1), est(7, 1), est(8, 1),
    est(0, 2), est(1, 2), est(2, 2), est(3, 2), est(4, 2), est(5, 2), est(6, 2), est(7, 2), est(8, 2),
    est(0, 3), est(1, 3), est(2, 3), est(3, 3), est(4, 3), est(5, 3), est(6, 3), est(7, 3), est(8, 3),
    Variable::parameter(DET_B_MIN, "det_B_min", 1e-9, "Smallest det(B_hat) accepted; a step that would go below it is discarded").min(0.0),
    Variable::parameter(SAMPLE_PERIOD, "sample_period", 1e-3,
        "Model Exchange: > 0 runs the sampled-data algorithm of Co-Simulation with time events every sample_period; 0 runs the continuous-time controller with quantizer state events. Co-Simulation samples at every communication point and ignores it").unit("s").min(0.0),
    Variable::parameter(HYSTERESIS, "quantizer_hysteresis", 0.01,
        "Model Exchange, continuous mode only (beyond the paper): q(u) changes only once u is this far past a cell boundary, which bounds the switching rate when the loop slides along a boundary").unit("V").min(0.0),
    Variable::parameter(MAX_EVENT_RATE, "max_event_rate", 1e5,
        "Model Exchange, continuous mode: quantizer switches faster than this on average over a block of 100 switches end the simulation with a Discard status (event storm guard)").unit("1/s").min(0.0),
    Variable::derivative(DER[0], "der(theta1_hat_1)", HAT[0], "Proj{Gamma1 phi1 z3}, eq. (24)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[1], "der(theta1_hat_2)", HAT[1], "Proj{Gamma1 phi1 z3}, eq. (24)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[2], "der(theta1_hat_3)", HAT[2], "Proj{Gamma1 phi1 z3}, eq. (24)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[3], "der(theta2_hat_1)", HAT[3], "Proj{Gamma2 phi2 z4}, eq. (25)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[4], "der(theta2_hat_2)", HAT[4], "Proj{Gamma2 phi2 z4}, eq. (25)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[5], "der(beta1_hat_1)", HAT[5], "Proj{Gamma3 u z3}, eq. (26)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[6], "der(beta1_hat_2)", HAT[6], "Proj{Gamma3 u z3}, eq. (26)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[7], "der(beta2_hat_1)", HAT[7], "Proj{Gamma4 u z4}, eq. (27)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[8], "der(beta2_hat_2)", HAT[8], "Proj{Gamma4 u z4}, eq. (27)").depends_on(INPUTS_AND_ESTIMATES).and_time(),
    Variable::derivative(DER[9], "der(z_track)", Z_TRACK, "z1^2 + z2^2, eq. (46)").unit("rad2").depends_on(&[0, 1, 4, 7]).and_time(),
    Variable::derivative(DER[10], "der(u_total)", U_TOTAL, "q(u1)^2 + q(u2)^2, eq. (47)").unit("V2").depends_on(INPUTS_AND_ESTIMATES).and_time(),
];

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "QuantizedAdaptiveController",
    description: "Adaptive backstepping controller of the 2-DOF helicopter with uniformly quantized inputs, eqs. (8)-(27)",
    variables: &VARIABLES,
    documentation: include_str!("controller.html"),
    states: &STATES,
    derivatives: &DER,
    event_indicators: 2,
    directional_derivatives: true,
    clock: Some(SampleClock {
        vr: SAMPLE_CLOCK,
        name: "sample",
        description: "Ticks every sample_period (> 0): the sampled-data algorithm computes q(u) and the estimates' update at each tick; Model Exchange, and Co-Simulation with event mode (without it, every communication point is a sample). The ticks are also announced as time events (nextEventTime): an importer that does not activate the clock gets the same samples; activating it off a tick is an error",
        period: SAMPLE_PERIOD,
        clocked: &U,
    }),
    // The paper's experiment: 50 s, the 1 ms communication step of its simulation.
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 50.0, step_size: 1e-3 },
    reference: Some(crate::PAPER),
    units: crate::UNITS,
    ..ModelInfo::DEFAULT
};

/// Uniform quantizer, eq. (8): levels u_{k,i} = u_{k,0} + i·l for i ≥ 1 and 0 inside the dead
/// zone |u| < u_{k,0} + l/2. An interval l = 0 means no quantization.
pub fn quantize(u: f64, l: f64, u0: f64) -> f64 {
    if l == 0.0 {
        return u;
    }
    let a = u.abs();
    if a < u0 + 0.5 * l {
        return 0.0;
    }
    let i = ((a - u0) / l + 0.5).floor();
    (u0 + i * l).copysign(u)
}

/// Largest quantization error δ_k of eq. (40); zero without quantization.
pub fn delta(l: f64, u0: f64) -> f64 {
    if l == 0.0 { 0.0 } else { (u0 + 0.5 * l).max(0.5 * l) }
}

/// The cell [lo, hi) of eq. (8) whose level is `q`, in u.
fn cell(q: f64, l: f64, u0: f64) -> (f64, f64) {
    if q == 0.0 {
        return (-(u0 + 0.5 * l), u0 + 0.5 * l);
    }
    let (lo, hi) = (q.abs() - 0.5 * l, q.abs() + 0.5 * l);
    if q > 0.0 { (lo, hi) } else { (-hi, -lo) }
}

/// The neighbouring level of `q` above (`up`) or below it. Levels are numbered n ∈ ℤ with
/// level(n) = sgn(n)·(u_{k,0} + |n|·l) and level(0) = 0 (eq. 8).
fn neighbour(q: f64, l: f64, u0: f64, up: bool) -> f64 {
    let n = if q == 0.0 { 0.0 } else { ((q.abs() - u0) / l).round().copysign(q) };
    let m = if up { n + 1.0 } else { n - 1.0 };
    if m == 0.0 { 0.0 } else { (u0 + m.abs() * l).copysign(m) }
}

/// sin and cos of the last argument seen. In the usual exchange order {set x(t_k); doStep;
/// get u(t_k + h)} the law is evaluated twice per step: in doStep with the new x and the
/// reference at t_k, which the get before it already took; at the get with the held x, whose
/// pitch the doStep before it already took. Each sincos changes once per step; remembering the
/// last one halves them. A cache, not state: keyed by the argument's bits, it returns what
/// `libm::sincos` would (starting at NaN, whose sincos is NaN), so it is not saved in the FMU
/// state and any restore leaves it right.
#[derive(Clone, Copy)]
struct SincosMemo {
    arg: f64,
    value: (f64, f64),
}

impl SincosMemo {
    const EMPTY: SincosMemo = SincosMemo { arg: f64::NAN, value: (f64::NAN, f64::NAN) };

    #[inline(always)]
    fn sincos(&mut self, x: f64) -> (f64, f64) {
        if x.to_bits() != self.arg.to_bits() {
            *self = SincosMemo { arg: x, value: libm::sincos(x) };
        }
        self.value
    }
}

/// How the controller runs: Co-Simulation, or Model Exchange sampled or continuous.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    CoSimulation,
    Sampled,
    Continuous,
}

pub struct Controller {
    /// Indexed by value reference; an array, so that constant references need no bounds check.
    v: [f64; N],
    drive: Drive,
    initialized: bool,
    /// τ of eqs. (24)–(27) at the last sample, before Γ and projection.
    tau: [f64; 9],
    /// sin/cos of the pitch (eq. 4) and of the reference's phases.
    pitch_trig: SincosMemo,
    reference_trig: [SincosMemo; 2],
    /// Model Exchange, sampled mode: the samples taken.
    schedule: SampleSchedule,
    /// Model Exchange, continuous mode: when the current block of switches began, and how many
    /// it holds so far (the storm guard measures the rate over blocks of `STORM_BLOCK`).
    window: f64,
    switches: f64,
}

const HIDDEN: usize = 14;
/// Switches per block of the storm guard: enough to average out a burst at a real crossing,
/// few enough that a storm is stopped after at most twice as many events.
const STORM_BLOCK: f64 = 100.0;

impl Default for Controller {
    fn default() -> Self {
        Self::new()
    }
}

impl Controller {
    pub fn new() -> Self {
        // Calculated values are derived when the instance first refreshes.
        Controller {
            v: INFO.start_values().try_into().expect("one value per variable"),
            drive: Drive::CoSimulation,
            initialized: false,
            tau: [0.0; 9],
            pitch_trig: SincosMemo::EMPTY,
            reference_trig: [SincosMemo::EMPTY; 2],
            schedule: SampleSchedule::start(0.0),
            window: 0.0,
            switches: 0.0,
        }
    }

    fn r(&self, vr: u32) -> f64 {
        self.v[vr as usize]
    }

    fn set(&mut self, vr: u32, value: f64) {
        self.v[vr as usize] = value;
    }

    fn mode(&self) -> Mode {
        match (self.drive, self.r(SAMPLE_PERIOD) > 0.0) {
            (Drive::CoSimulation, _) | (Drive::EventCoSimulation, false) => Mode::CoSimulation,
            (Drive::EventCoSimulation | Drive::ModelExchange, true) => Mode::Sampled,
            (Drive::ModelExchange, false) => Mode::Continuous,
        }
    }

    /// The estimates used by the control law: the states clamped to their box. In
    /// Co-Simulation they are always inside; a Model Exchange integrator may overshoot a bound
    /// by its tolerance.
    fn estimates(&self) -> [f64; 9] {
        core::array::from_fn(|i| self.project(i, self.r(HAT[i])))
    }

    /// The box of estimate i. Not `f64::clamp`: before validation the bounds may be crossed,
    /// and a panic is no answer to a bad parameter.
    fn project(&self, i: usize, x: f64) -> f64 {
        x.max(self.r(HAT_MIN[i])).min(self.r(HAT_MAX[i]))
    }

    /// det B̂ with B̂ = [β̂1; β̂2] (eq. 20) and β̂2 = [−β̂2,1, β̂2,2] (eq. 23).
    fn det(hat: &[f64; 9]) -> f64 {
        hat[5] * hat[8] - hat[6] * hat[7]
    }

    /// B̂⁻¹ v (eq. 19) with rows β̂1 = [β̂11, β̂12], β̂2 = [−β̂21, β̂22] (eqs. 20, 23), det = det B̂.
    fn solve(hat: &[f64; 9], det: f64, v: [f64; 2]) -> [f64; 2] {
        [(hat[8] * v[0] - hat[6] * v[1]) / det, (-hat[7] * v[0] + hat[5] * v[1]) / det]
    }

    /// How `update_outputs` evaluates the control law now: `Some(requantize)` when it samples
    /// the current inputs (see `sample`), `None` when the outputs and τ are held (Model
    /// Exchange, sampled mode, between sample events).
    fn evaluation(&self) -> Option<bool> {
        match (self.initialized, self.mode()) {
            // Co-Simulation samples whenever inputs are set at a communication point; during
            // initialization every mode computes its initial outputs that way.
            (false, _) | (true, Mode::CoSimulation) => Some(true),
            // Sampled mode: outputs and τ are held between the sample events.
            (true, Mode::Sampled) => None,
            // Continuous mode: u follows the inputs; q keeps its level until an event.
            (true, Mode::Continuous) => Some(false),
        }
    }

    /// Proj{·} of eqs. (24)–(27), element-wise: is the rate Γτ of estimate i held at zero
    /// because the estimate sits on (or beyond) a bound and the rate points outward?
    fn blocked(&self, i: usize, rate: f64) -> bool {
        let x = self.r(HAT[i]);
        (x <= self.r(HAT_MIN[i]) && rate < 0.0) || (x >= self.r(HAT_MAX[i]) && rate > 0.0)
    }

    /// Eq. (45) with β = β̂(0), as the paper does for Fig. 8.
    fn mu(&self) -> f64 {
        let d = [delta(self.r(L[0]), self.r(U0[0])), delta(self.r(L[1]), self.r(U0[1]))];
        let b = HAT0.map(|vr| self.r(vr));
        let n1 = libm::hypot(b[5] * d[0], b[6] * d[1]);
        let n2 = libm::hypot(b[7] * d[0], b[8] * d[1]);
        let c0 = C.iter().map(|&vr| self.r(vr)).fold(f64::INFINITY, f64::min);
        libm::hypot(n1, n2) / (self.r(LAMBDA) * c0)
    }

    fn reference(&mut self, t: f64) -> [f64; 6] {
        if self.r(EXTERNAL_REFERENCE) != 0.0 {
            return REF_EXT.map(|vr| self.r(vr));
        }
        let w = [2.0 * PI * self.r(REF_GEN[1]), 2.0 * PI * self.r(REF_GEN[4])];
        let pitch_trig = self.reference_trig[0].sincos(w[0] * t);
        // Both axes run at the same frequency by default: one sincos serves both, to the bit.
        let yaw_trig = if w[1] == w[0] { pitch_trig } else { self.reference_trig[1].sincos(w[1] * t) };
        let axis = |k: usize, (s, c): (f64, f64)| {
            let (a, o, w) = (self.r(REF_GEN[3 * k]), self.r(REF_GEN[3 * k + 2]), w[k]);
            [o + a * s, a * w * c, -a * w * w * s]
        };
        let (p, y) = (axis(0, pitch_trig), axis(1, yaw_trig));
        [p[0], p[1], p[2], y[0], y[1], y[2]]
    }

    fn measured(&self) -> [f64; 4] {
        MEASURED.map(|vr| self.r(vr))
    }

    /// The control law at time t from the current inputs and estimates: z (9)–(14), u (19)–(23),
    /// and τ of (24)–(27). With `requantize`, q(u) follows eq. (8); otherwise the quantizer keeps
    /// its level (Model Exchange, continuous mode, where q changes only at events).
    fn sample(&mut self, t: f64, requantize: bool) {
        let x = self.measured();
        let r = self.reference(t);
        let [c1, c2, c3, c4] = C.map(|vr| self.r(vr));
        let hat = self.estimates();
        let z1 = x[0] - r[0]; // (9)
        let z2 = x[1] - r[3]; // (10)
        let z3 = x[2] + c1 * z1 - r[1]; // (11) with alpha1 = -c1 z1 (13)
        let z4 = x[3] + c2 * z2 - r[4]; // (12) with alpha2 = -c2 z2 (14)
        let (phi1, phi2) = regressors_at(&x, self.pitch_trig.sincos(x[0]), self.r(PHI2_PRINTED) != 0.0); // (4)
        let phi1_theta = phi1[0] * hat[0] + phi1[1] * hat[1] + phi1[2] * hat[2];
        let phi2_theta = phi2[0] * hat[3] + phi2[1] * hat[4];
        let ub1 = -z1 - phi1_theta - c3 * z3 - c1 * (x[2] - r[1]) + r[2]; // (21)
        let ub2 = -z2 - phi2_theta - c4 * z4 - c2 * (x[3] - r[4]) + r[5]; // (22)
        let det = Self::det(&hat);
        let [u1, u2] = Self::solve(&hat, det, [ub1, ub2]); // (19)
        // q(u) of eq. (8); between events of the continuous mode a quantized input keeps its
        // level, while an unquantized one (l = 0) is u itself.
        let q = |k: usize, u: f64| {
            let (l, u0) = (self.r(L[k]), self.r(U0[k]));
            if requantize || l == 0.0 { quantize(u, l, u0) } else { self.r(U[k]) }
        };
        let (q1, q2) = (q(0, u1), q(1, u2));
        for (vr, value) in [
            (Z[0], z1), (Z[1], z2), (Z[2], z3), (Z[3], z4),
            (Z_NORM, (z1 * z1 + z2 * z2 + z3 * z3 + z4 * z4).sqrt()),
            (U_UNQUANTIZED[0], u1), (U_UNQUANTIZED[1], u2),
            (U[0], q1), (U[1], q2),
            (D[0], q1 - u1), (D[1], q2 - u2), // (39)
            (DET_B_HAT, det),
        ] {
            self.set(vr, value);
        }
        for (vr, value) in REF.into_iter().zip(r) {
            self.set(vr, value);
        }
        // τ of the update laws: φ1 z3 (24), φ2 z4 (25), u z3 (26), u z4 (27).
        self.tau = [phi1[0] * z3, phi1[1] * z3, phi1[2] * z3, phi2[0] * z4, phi2[1] * z4, u1 * z3, u2 * z3, u1 * z4, u2 * z4];
    }

    /// Derivatives of the states from the last sample: Proj{Γτ} (element-wise box projection,
    /// which satisfies (28) for diagonal Γ) and the integrands of (46), (47).
    fn rates(&mut self) {
        for i in 0..9 {
            let rate = self.r(GAMMA[i]) * self.tau[i];
            self.set(DER[i], if self.blocked(i, rate) { 0.0 } else { rate });
        }
        let [z_track, u_total] = self.integrands();
        self.set(DER[9], z_track);
        self.set(DER[10], u_total);
    }

    /// The integrands of z_track (46) and u_total (47, of the applied voltages q(u)) at the
    /// last sample.
    fn integrands(&self) -> [f64; 2] {
        let (z1, z2, q1, q2) = (self.r(Z[0]), self.r(Z[1]), self.r(U[0]), self.r(U[1]));
        [z1 * z1 + z2 * z2, q1 * q1 + q2 * q2]
    }

    /// Continuous mode: the distance of u_k, inside its cell widened by the hysteresis, to the
    /// nearer edge; it crosses zero when u_k leaves the cell.
    fn indicator(&self, k: usize) -> f64 {
        let (l, u0) = (self.r(L[k]), self.r(U0[k]));
        if l == 0.0 {
            return 1.0;
        }
        let half = 0.5 * self.r(HYSTERESIS);
        let (lo, hi) = cell(self.r(U[k]), l, u0);
        let u = self.r(U_UNQUANTIZED[k]);
        (u - (lo - half)).min((hi + half) - u)
    }

    /// The direction in which a known moves what the control law reads: the measured x, the
    /// reference (only the external inputs, and only when they are used) and the estimates as
    /// the control law sees them, clamped to their box (eq. 19 uses `estimates`). The clamp's
    /// derivative is 1 strictly inside the box and 0 on or beyond a bound: there the clamped
    /// branch is the one evaluated. `None` if `known` is neither an input nor a state.
    fn seed(&self, known: u32) -> Option<([f64; 4], [f64; 6], [f64; 9])> {
        let (mut x, mut r, mut hat) = ([0.0; 4], [0.0; 6], [0.0; 9]);
        if let Some(j) = MEASURED.iter().position(|&vr| vr == known) {
            x[j] = 1.0;
        } else if let Some(j) = REF_EXT.iter().position(|&vr| vr == known) {
            r[j] = (self.r(EXTERNAL_REFERENCE) != 0.0) as u8 as f64;
        } else if let Some(i) = HAT.iter().position(|&vr| vr == known) {
            let v = self.r(HAT[i]);
            hat[i] = (self.r(HAT_MIN[i]) < v && v < self.r(HAT_MAX[i])) as u8 as f64;
        } else if known != Z_TRACK && known != U_TOTAL {
            return None;
        }
        Some((x, r, hat))
    }

    /// ∂(value)/∂known for every value, indexed by value reference, at the current values
    /// (the instance refreshed the outputs and τ first); the entries of the outputs and the
    /// derivatives are the partial derivatives of `Model::partial`. Eqs. (9)–(27)
    /// differentiated, on the branches the code evaluates:
    /// * q(u) of eq. (8) is piecewise constant: ∂q/∂u = 0 for l > 0 (exact between the jumps,
    ///   and in the continuous mode q is a discrete state anyway), 1 for l = 0 (q = u);
    /// * Proj{·}: a rate held at zero on a bound has derivative 0, otherwise ∂(Γτ);
    /// * z_norm at z = 0 (not differentiable): 0;
    /// * sampled mode between samples: every calculated output and τ are held, so only the
    ///   states' own outputs move (identity).
    fn column(&self, known: u32) -> Option<[f64; N]> {
        let (dx, dr, dh) = self.seed(known)?;
        let mut col = [0.0; N];
        // The estimates and the integrals are outputs and states at once.
        col[known as usize] = 1.0;
        if self.evaluation().is_none() {
            return Some(col);
        }
        let x = self.measured();
        let [c1, c2, c3, c4] = C.map(|vr| self.r(vr));
        let hat = self.estimates();
        let [z1, z2, z3, z4] = Z.map(|vr| self.r(vr));
        let u = U_UNQUANTIZED.map(|vr| self.r(vr));
        let q = U.map(|vr| self.r(vr));
        let dz1 = dx[0] - dr[0]; // (9)
        let dz2 = dx[1] - dr[3]; // (10)
        let dz3 = dx[2] + c1 * dz1 - dr[1]; // (11), (13)
        let dz4 = dx[3] + c2 * dz2 - dr[4]; // (12), (14)
        let printed = self.r(PHI2_PRINTED) != 0.0;
        let (phi1, phi2) = regressors(&x, printed); // (4)
        let (j1, j2) = regressor_jacobian(&x, printed);
        let along = |g: &[f64; 4]| g[0] * dx[0] + g[1] * dx[1] + g[2] * dx[2] + g[3] * dx[3];
        let (dphi1, dphi2) = (j1.map(|g| along(&g)), j2.map(|g| along(&g)));
        // d(φᵀθ̂) = dφᵀθ̂ + φᵀdθ̂
        let dphi1_theta = (0..3).map(|k| dphi1[k] * hat[k] + phi1[k] * dh[k]).sum::<f64>();
        let dphi2_theta = (0..2).map(|k| dphi2[k] * hat[3 + k] + phi2[k] * dh[3 + k]).sum::<f64>();
        let dub1 = -dz1 - dphi1_theta - c3 * dz3 - c1 * (dx[2] - dr[1]) + dr[2]; // (21)
        let dub2 = -dz2 - dphi2_theta - c4 * dz4 - c2 * (dx[3] - dr[4]) + dr[5]; // (22)
        // B̂u = ū (19): dB̂·u + B̂·du = dū.
        let du = Self::solve(&hat, Self::det(&hat), [dub1 - dh[5] * u[0] - dh[6] * u[1], dub2 - dh[7] * u[0] - dh[8] * u[1]]);
        let dq: [f64; 2] = core::array::from_fn(|k| if self.r(L[k]) == 0.0 { du[k] } else { 0.0 }); // (8)
        let z_norm = self.r(Z_NORM);
        let dz_norm = if z_norm > 0.0 { (z1 * dz1 + z2 * dz2 + z3 * dz3 + z4 * dz4) / z_norm } else { 0.0 };
        // τ of (24)–(27): φ1 z3, φ2 z4, u z3, u z4.
        let dtau = [
            dphi1[0] * z3 + phi1[0] * dz3, dphi1[1] * z3 + phi1[1] * dz3, dphi1[2] * z3 + phi1[2] * dz3,
            dphi2[0] * z4 + phi2[0] * dz4, dphi2[1] * z4 + phi2[1] * dz4,
            du[0] * z3 + u[0] * dz3, du[1] * z3 + u[1] * dz3, du[0] * z4 + u[0] * dz4, du[1] * z4 + u[1] * dz4,
        ];
        for (vr, value) in [
            (Z[0], dz1), (Z[1], dz2), (Z[2], dz3), (Z[3], dz4), (Z_NORM, dz_norm),
            (U_UNQUANTIZED[0], du[0]), (U_UNQUANTIZED[1], du[1]),
            (U[0], dq[0]), (U[1], dq[1]),
            (D[0], dq[0] - du[0]), (D[1], dq[1] - du[1]), // (39)
            (DET_B_HAT, dh[5] * hat[8] + hat[5] * dh[8] - dh[6] * hat[7] - hat[6] * dh[7]),
            (DER[9], 2.0 * (z1 * dz1 + z2 * dz2)), // (46)
            (DER[10], 2.0 * (q[0] * dq[0] + q[1] * dq[1])), // (47)
        ] {
            col[vr as usize] = value;
        }
        for (vr, value) in REF.into_iter().zip(dr) {
            col[vr as usize] = value;
        }
        for i in 0..9 {
            let gamma = self.r(GAMMA[i]);
            col[DER[i] as usize] = if self.blocked(i, gamma * self.tau[i]) { 0.0 } else { gamma * dtau[i] };
        }
        Some(col)
    }
}

impl Model for Controller {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Controller::new()
    }

    fn values(&self) -> &[f64] {
        &self.v
    }
    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.v
    }

    fn configure(&mut self, drive: Drive) {
        self.drive = drive;
    }

    fn schedule(&self) -> Option<&SampleSchedule> {
        (self.initialized && self.mode() == Mode::Sampled).then_some(&self.schedule)
    }

    fn validate(&self) -> Result<(), String> {
        let name = |vr: u32| VARIABLES[vr as usize].name;
        for vr in C.into_iter().chain(GAMMA).chain([MAX_EVENT_RATE]) {
            if self.r(vr) <= 0.0 {
                return Err(format!("{} must be positive, is {}", name(vr), self.r(vr)));
            }
        }
        // sample_period, the hysteresis, the reference frequencies and l1, l2 are not negative
        // by their declared ranges, which the instance enforces.
        for k in 0..2 {
            let (l, u0) = (self.r(L[k]), self.r(U0[k]));
            if l > 0.0 && u0 <= -0.5 * l {
                return Err(format!("{} must exceed -l/2 (eq. 8), is {u0}", name(U0[k])));
            }
        }
        let lambda = self.r(LAMBDA);
        if !(lambda > 0.0 && lambda < 1.0) {
            return Err(format!("lambda must lie in (0, 1), is {lambda}"));
        }
        for i in 0..9 {
            let (lo, x0, hi) = (self.r(HAT_MIN[i]), self.r(HAT0[i]), self.r(HAT_MAX[i]));
            if !(lo <= x0 && x0 <= hi) {
                return Err(format!("{} = {x0} lies outside [{}, {}] = [{lo}, {hi}]", name(HAT0[i]), name(HAT_MIN[i]), name(HAT_MAX[i])));
            }
        }
        let det_min = self.r(DET_B_MIN);
        if det_min <= 0.0 {
            return Err(format!("det_B_min must be positive, is {det_min}"));
        }
        let det0 = Self::det(&HAT0.map(|vr| self.r(vr)));
        if det0 < det_min {
            return Err(format!("det(B_hat(0)) = {det0} is below det_B_min = {det_min}: B_hat(0) must be invertible (eq. 19)"));
        }
        Ok(())
    }

    fn update_parameters(&mut self) {
        if !self.initialized {
            for (hat, hat0) in HAT.into_iter().zip(HAT0) {
                self.set(hat, self.r(hat0));
            }
            self.set(Z_TRACK, 0.0);
            self.set(U_TOTAL, 0.0);
        }
        self.set(MU, self.mu());
    }

    fn update_outputs(&mut self, t: f64) {
        if let Some(requantize) = self.evaluation() {
            self.sample(t, requantize);
        }
    }

    fn update_derivatives(&mut self, _t: f64) {
        self.rates();
    }

    fn exit_initialization(&mut self, t: f64) {
        // The instance refreshed parameters and outputs at t just before: the first sample.
        self.initialized = true;
        self.schedule = SampleSchedule::start(t);
        self.window = t;
        self.switches = 0.0;
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), StepFailure> {
        // The outputs and τ hold the values at t_k (the instance refreshed them before this call).
        // With τ constant over the step, the projected flow is exactly the clamped Euler step.
        let mut hat = self.estimates();
        for i in 0..9 {
            hat[i] = self.project(i, hat[i] + h * self.r(GAMMA[i]) * self.tau[i]);
        }
        let det = Self::det(&hat);
        if !(det >= self.r(DET_B_MIN)) {
            return Err(StepFailure(format!(
                "det(B_hat) would fall to {det:e} at t = {}, below det_B_min = {:e}", t + h, self.r(DET_B_MIN))));
        }
        let [dz_track, du_total] = self.integrands();
        let z_track = self.r(Z_TRACK) + h * dz_track; // (46)
        let u_total = self.r(U_TOTAL) + h * du_total; // (47)
        if !(z_track.is_finite() && u_total.is_finite()) {
            return Err(StepFailure(format!("metrics became non-finite at t = {}", t + h)));
        }
        for (vr, value) in HAT.into_iter().zip(hat) {
            self.set(vr, value);
        }
        self.set(Z_TRACK, z_track);
        self.set(U_TOTAL, u_total);
        Ok(())
    }

    fn event_indicators(&mut self, _t: f64, out: &mut [f64]) {
        let continuous = self.mode() == Mode::Continuous;
        for (k, z) in out.iter_mut().enumerate().take(2) {
            *z = if continuous { self.indicator(k) } else { 1.0 };
        }
    }

    fn event_update(&mut self, t: f64) -> Result<EventUpdate, StepFailure> {
        match self.mode() {
            Mode::CoSimulation => Ok(EventUpdate::default()),
            Mode::Sampled => {
                let period = self.r(SAMPLE_PERIOD);
                if self.schedule.due(t, period) {
                    self.schedule.taken(t, period)?;
                    self.sample(t, true);
                }
                self.schedule.update(t, period)
            }
            Mode::Continuous => {
                // u is current: the instance refreshed the outputs before this call, and marks
                // them stale after it, so d and the rates follow the new levels by themselves.
                let mut switched = false;
                for k in 0..2 {
                    let (l, u0) = (self.r(L[k]), self.r(U0[k]));
                    if l == 0.0 {
                        continue;
                    }
                    let u = self.r(U_UNQUANTIZED[k]);
                    let q = self.r(U[k]);
                    // Left the (widened) cell, or on its edge as located by the importer.
                    if self.indicator(k) <= 1e-9 * (1.0 + u.abs()) {
                        let mut q_new = quantize(u, l, u0);
                        if q_new == q {
                            let (lo, hi) = cell(q, l, u0);
                            q_new = neighbour(q, l, u0, u > 0.5 * (lo + hi));
                        }
                        self.set(U[k], q_new);
                        switched = true;
                    }
                }
                if switched {
                    self.switches += 1.0;
                    if self.switches >= STORM_BLOCK {
                        let rate = self.switches / (t - self.window);
                        if !(rate <= self.r(MAX_EVENT_RATE)) {
                            return Err(StepFailure(format!(
                                "{STORM_BLOCK} quantizer switches within {:e} s of simulated time (at t = {t}), faster than max_event_rate = {}: the loop slides along a quantization boundary; use the sampled mode (sample_period > 0) or a larger quantizer_hysteresis",
                                t - self.window, self.r(MAX_EVENT_RATE))));
                        }
                        self.window = t;
                        self.switches = 0.0;
                    }
                }
                Ok(EventUpdate::default())
            }
        }
    }

    /// Outputs and state derivatives with respect to inputs and states: see `column` for the
    /// choices at the quantizer's jumps, the projection's bounds and per mode.
    fn partial(&self, unknown: u32, known: u32) -> Option<f64> {
        let v = VARIABLES.get(unknown as usize)?;
        if !(v.causality == Causality::Output || v.derivative_of.is_some()) {
            return None;
        }
        Some(self.column(known)?[unknown as usize])
    }

    fn nominals(&self, out: &mut [f64]) {
        // Integrators scale their absolute tolerance by these: the estimates span 0.0007 … 1.8.
        for (i, n) in out.iter_mut().enumerate() {
            *n = match i {
                0..9 => self.r(HAT0[i]).abs().max(1e-6),
                9 => 1e-4,
                _ => 1e3,
            };
        }
    }

    fn save_hidden(&self, out: &mut Vec<f64>) {
        out.push(self.initialized as u8 as f64);
        out.extend_from_slice(&self.tau);
        out.extend_from_slice(&[self.schedule.t0, self.schedule.index, self.window, self.switches]);
    }

    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String> {
        let flag = |x: f64| x == 0.0 || x == 1.0;
        // τ (hidden[1..10]) follows the inputs and may overflow with absurd ones, as the
        // outputs may; a state this FMU saved must be accepted back, so only the sampling
        // bookkeeping has to be finite.
        if hidden.len() != HIDDEN || !flag(hidden[0]) || hidden[10..].iter().any(|x| !x.is_finite()) {
            return Err("malformed controller state".into());
        }
        Ok(())
    }

    fn restore_hidden(&mut self, hidden: &[f64]) {
        self.initialized = hidden[0] == 1.0;
        self.tau.copy_from_slice(&hidden[1..10]);
        [self.schedule.t0, self.schedule.index, self.window, self.switches] = [hidden[10], hidden[11], hidden[12], hidden[13]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantizer_levels_follow_eq_8() {
        assert_eq!(quantize(0.49, 1.0, 0.0), 0.0);
        assert_eq!(quantize(0.5, 1.0, 0.0), 1.0);
        assert_eq!(quantize(1.49, 1.0, 0.0), 1.0);
        assert_eq!(quantize(-1.5, 1.0, 0.0), -2.0);
        assert_eq!(quantize(0.3, 0.0, 0.0), 0.3);
        // With u_{k,0} = 0.2 the dead zone widens to 0.7 and the levels are 1.2, 2.2, ...
        assert_eq!(quantize(0.69, 1.0, 0.2), 0.0);
        assert_eq!(quantize(0.7, 1.0, 0.2), 1.2);
        assert_eq!(quantize(1.71, 1.0, 0.2), 2.2);
        for k in -300..300 {
            let u = k as f64 * 0.037;
            assert!((quantize(u, 1.0, 0.0) - u).abs() <= delta(1.0, 0.0));
        }
    }

    #[test]
    fn mu_for_the_paper_scenario() {
        let mut c = Controller::new();
        c.set(L[0], 1.0);
        c.set(L[1], 1.0);
        c.update_parameters();
        let mu = c.r(MU);
        assert!((mu - 0.0210).abs() < 5e-4, "mu = {mu}");
    }

    #[test]
    fn cells_and_neighbours_tile_the_line() {
        for (l, u0) in [(1.0, 0.0), (0.5, 0.2), (1.5, -0.3)] {
            let mut q = 0.0;
            for _ in 0..5 {
                let up = neighbour(q, l, u0, true);
                assert!((cell(q, l, u0).1 - cell(up, l, u0).0).abs() < 1e-12, "cells of {q} and {up} touch");
                assert_eq!(neighbour(up, l, u0, false), q);
                let (lo, hi) = cell(up, l, u0);
                assert_eq!(quantize(0.5 * (lo + hi), l, u0), up);
                q = up;
            }
            assert_eq!(neighbour(0.0, l, u0, false), -neighbour(0.0, l, u0, true));
        }
    }

    /// The choices of `column`, one by one; tests/model_exchange.rs checks every pair against
    /// central differences through the FFI.
    #[test]
    fn partials_follow_the_documented_choices() {
        let mut c = Controller::new();
        c.set(L[0], 1.0);
        c.update_parameters();
        c.set(PITCH, 0.3);
        c.update_outputs(1.0);
        // l = 1: q is piecewise constant, u and d = q − u are not; l = 0 (u2): q = u.
        let du = c.partial(U_UNQUANTIZED[0], PITCH).unwrap();
        assert!(du.abs() > 1.0, "{du}");
        assert_eq!(c.partial(U[0], PITCH), Some(0.0));
        assert_eq!(c.partial(D[0], PITCH), Some(-du));
        assert_eq!(c.partial(U[1], PITCH), c.partial(U_UNQUANTIZED[1], PITCH));
        assert_eq!(c.partial(D[1], PITCH), Some(0.0));
        // An estimate on the bound its rate points to: the clamped branch, for the control
        // law and the (held) rate.
        assert_ne!(c.partial(U_UNQUANTIZED[0], HAT[5]), Some(0.0));
        assert_ne!(c.partial(DER[5], PITCH), Some(0.0));
        let outward = if c.tau[5] < 0.0 { HAT_MIN[5] } else { HAT_MAX[5] };
        c.set(HAT[5], c.r(outward));
        c.update_outputs(1.0);
        assert!(c.blocked(5, c.r(GAMMA[5]) * c.tau[5]));
        for vr in [U_UNQUANTIZED[0], DET_B_HAT, DER[5], DER[6]] {
            assert_eq!(c.partial(vr, HAT[5]), Some(0.0));
        }
        assert_eq!(c.partial(HAT[5], HAT[5]), Some(1.0));
        assert_eq!(c.partial(DER[5], PITCH), Some(0.0));
        assert_ne!(c.partial(DER[6], PITCH), Some(0.0));
        // Model Exchange, sampled mode, after initialization: all held but the states.
        let mut m = Controller::new();
        m.configure(Drive::ModelExchange);
        m.update_parameters();
        m.update_outputs(0.0);
        m.exit_initialization(0.0);
        for vr in [U[0], U_UNQUANTIZED[0], Z[0], DER[0], DER[9]] {
            assert_eq!(m.partial(vr, PITCH), Some(0.0));
        }
        assert_eq!(m.partial(HAT[0], HAT[0]), Some(1.0));
        assert_eq!(m.partial(DER[5], HAT[5]), Some(0.0));
        // Continuous mode: live again.
        m.set(SAMPLE_PERIOD, 0.0);
        m.set(PITCH, 0.3);
        m.update_outputs(0.0);
        assert!(m.partial(U_UNQUANTIZED[0], PITCH).unwrap().abs() > 1.0);
        // Only outputs and derivatives with respect to inputs and states.
        assert_eq!(m.partial(U[0], C[0]), None);
        assert_eq!(m.partial(PITCH, YAW), None);
        assert_eq!(m.partial(C[0], PITCH), None);
    }

    #[test]
    fn default_box_is_sign_aware() {
        for x in HAT0_DEFAULT {
            let (lo, hi) = (lower(x), upper(x));
            assert!(lo < x && x < hi && lo * hi > 0.0);
        }
    }
}
