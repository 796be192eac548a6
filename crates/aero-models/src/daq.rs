//! `AeroDAQ`: the data acquisition between the plant and the controller, the sensing and
//! actuation of a real Quanser Aero loop that the paper's simulation leaves out:
//! encoder quantization of the angles, rates estimated from the encoder by a filtered backward
//! difference, seeded Gaussian sensor noise, a transport delay of whole samples, and the
//! amplifier's voltage limit. Every effect is off by default, and then every output is its
//! input, to the bit: the 3-FMU loop plant → AeroDAQ → controller → AeroDAQ → plant is the
//! 2-FMU loop.
//!
//! Sampled data, like the controller: the measurement path samples its inputs at t_k (every
//! communication point in Co-Simulation; every `sample_period`, announced as time events and,
//! in FMI 3.0, as the ticks of the clock `sample`, in Model Exchange and in FMI 3.0
//! Co-Simulation with Event Mode) and holds
//! its outputs between samples. A sample is *committed* (the filter, the delay line and the
//! noise generator advance) only by doStep or by the event update that takes it; evaluating the
//! outputs again, in any order of gets and sets, computes the same sample from the same state.
//! The voltage path u = sat(u_cmd) is memoryless and follows u_cmd at once in every mode (the
//! controller's q(u) is already held between its samples; see daq.html).

use fmu_core::model::{DefaultExperiment, Drive, EventUpdate, Model, ModelInfo, SampleClock, SampleSchedule, StepFailure};
use fmu_core::variables::Variable;
use core::f64::consts::TAU;

pub const PITCH: u32 = 0;
pub const YAW: u32 = 1;
pub const PITCH_RATE: u32 = 2;
pub const YAW_RATE: u32 = 3;
/// The true plant outputs, in the order of `MEAS`.
pub const TRUE: [u32; 4] = [PITCH, YAW, PITCH_RATE, YAW_RATE];
pub const U_CMD: [u32; 2] = [4, 5];
/// The measured outputs: pitch, yaw, pitch rate, yaw rate.
pub const MEAS: [u32; 4] = [6, 7, 8, 9];
pub const U: [u32; 2] = [10, 11];
pub const SAMPLE_PERIOD: u32 = 12;
pub const VOLTAGE_LIMIT: u32 = 13;
pub const ENCODER_COUNTS: u32 = 14;
pub const YAW_ENCODER_COUNTS: u32 = 15;
pub const ENCODER_FLOOR: u32 = 16;
pub const RATE_FILTER_CUTOFF: u32 = 17;
pub const NOISE_ANGLE_STD: u32 = 18;
pub const NOISE_RATE_STD: u32 = 19;
pub const NOISE_SEED: u32 = 20;
pub const DELAY_SAMPLES: u32 = 21;
/// The sample clock (FMI 3.0 only), outside the variable table.
pub const SAMPLE_CLOCK: u32 = 1000;

/// The longest transport delay, in samples: the delay line is a fixed array (no allocation).
pub const MAX_DELAY: usize = 100;
/// Slots of the delay line: one more than the longest delay, so that the sample being committed
/// never overwrites the one the outputs show.
const LINE: usize = MAX_DELAY + 1;
/// Whole-number parameters are Reals: one declaration for both FMI versions, and FMI 2.0's
/// Integer has 32 bits, too few for a 53-bit seed. These bounds keep them exact in an f64 and
/// in a u64.
const MAX_WHOLE: f64 = 9_007_199_254_740_991.0; // 2^53 − 1

/// The number of variables; the value array has one slot per value reference.
pub const N: usize = 22;

pub static VARIABLES: [Variable; N] = [
    Variable::input(PITCH, "pitch", 0.0, "True pitch angle x1 (from the plant)").unit("rad").display("deg"),
    Variable::input(YAW, "yaw", 0.0, "True yaw angle x2 (from the plant)").unit("rad").display("deg"),
    Variable::input(PITCH_RATE, "pitch_rate", 0.0, "True pitch rate x3 (from the plant)").unit("rad/s"),
    Variable::input(YAW_RATE, "yaw_rate", 0.0, "True yaw rate x4 (from the plant)").unit("rad/s"),
    Variable::input(U_CMD[0], "u1_cmd", 0.0, "Commanded main motor voltage q(u1) (from the controller)").unit("V"),
    Variable::input(U_CMD[1], "u2_cmd", 0.0, "Commanded tail motor voltage q(u2) (from the controller)").unit("V"),
    // Discrete: they change only at samples. Each depends on its own true value and, through
    // the rate filter, the rates on the angles; with a delay the dependence is not direct, but
    // the declared structure is a fixed superset.
    Variable::output(MEAS[0], "pitch_meas", "Measured pitch: the encoder reading of pitch + noise, delayed by delay_samples").unit("rad").display("deg").discrete().depends_on(&[PITCH]),
    Variable::output(MEAS[1], "yaw_meas", "Measured yaw: the encoder reading of yaw + noise, delayed by delay_samples").unit("rad").display("deg").discrete().depends_on(&[YAW]),
    Variable::output(MEAS[2], "pitch_rate_meas", "Measured pitch rate: the true rate (rate_filter_cutoff = 0) or its filtered-difference estimate from pitch_meas's encoder reading, + noise, delayed").unit("rad/s").discrete().depends_on(&[PITCH, PITCH_RATE]),
    Variable::output(MEAS[3], "yaw_rate_meas", "Measured yaw rate: the true rate (rate_filter_cutoff = 0) or its filtered-difference estimate from yaw_meas's encoder reading, + noise, delayed").unit("rad/s").discrete().depends_on(&[YAW, YAW_RATE]),
    Variable::output(U[0], "u1", "Applied main motor voltage sat(u1_cmd) = clamp(u1_cmd, -voltage_limit, voltage_limit), u1_cmd itself if voltage_limit = 0; memoryless, not sampled").unit("V").depends_on(&[4]),
    Variable::output(U[1], "u2", "Applied tail motor voltage sat(u2_cmd), as u1").unit("V").depends_on(&[5]),
    Variable::parameter(SAMPLE_PERIOD, "sample_period", 1e-3,
        "Sample period T > 0 of Model Exchange (time events) and of the FMI 3.0 clock 'sample'; Co-Simulation samples at every communication point and ignores it. The rate filter divides by the time elapsed between samples").unit("s").min(0.0),
    Variable::parameter(VOLTAGE_LIMIT, "voltage_limit", 0.0,
        "Amplifier saturation |u| <= voltage_limit after the controller's quantizer; 0 = off. The Quanser Aero's amplifier: 24 V").unit("V").min(0.0),
    Variable::parameter(ENCODER_COUNTS, "encoder_counts", 0.0,
        "Encoder counts per revolution N (a whole number, validated at the end of initialization); the angles read as whole counts of 2 pi/N. 0 = exact angles. Quanser Aero: 2048 for pitch (quadrature). Applies to yaw too unless yaw_encoder_counts > 0").range(0.0, MAX_WHOLE),
    Variable::parameter(YAW_ENCODER_COUNTS, "yaw_encoder_counts", 0.0,
        "Counts per revolution of the yaw encoder (a whole number) if > 0; 0 = encoder_counts. Quanser Aero: 4096").range(0.0, MAX_WHOLE),
    Variable::flag(ENCODER_FLOOR, "encoder_floor", false,
        "false: the reading is the nearest count, round(x N/(2 pi)) (error within +-half a count, zero mean); true: the count of the last edge passed, floor(x N/(2 pi)), as a counter zeroed at x = 0 reads (error in [0, 1) count below the angle)"),
    Variable::parameter(RATE_FILTER_CUTOFF, "rate_filter_cutoff", 0.0,
        "0: pass the true rates through; f_c > 0: estimate each rate from the measured angle, w_k = w_{k-1} + a ((th_k - th_{k-1})/T_k - w_{k-1}), a = 1 - exp(-2 pi f_c T_k), T_k the time since the previous sample, w_0 = the true rate at the first sample").unit("Hz").min(0.0),
    Variable::parameter(NOISE_ANGLE_STD, "noise_angle_std", 0.0,
        "Standard deviation of the Gaussian noise added to each true angle before the encoder (so a reading stays a whole count); 0 = off").unit("rad").min(0.0),
    Variable::parameter(NOISE_RATE_STD, "noise_rate_std", 0.0,
        "Standard deviation of the Gaussian noise added to each rate (true or estimated); 0 = off").unit("rad/s").min(0.0),
    Variable::parameter(NOISE_SEED, "noise_seed", 0.0,
        "Seed of the noise generator (a whole number in [0, 2^53 - 1]); xoshiro256** seeded by splitmix64, normals by Box-Muller, four per sample; its state is part of the FMU state").range(0.0, MAX_WHOLE),
    Variable::parameter(DELAY_SAMPLES, "delay_samples", 0.0,
        "Transport delay d of the measurement path in whole samples (a whole number in [0, 100]): the outputs at sample k are the measurement of sample k - d, and that of the first sample while k < d; 0 = off").range(0.0, MAX_DELAY as f64),
];

pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "AeroDAQ",
    description: "Data acquisition of the Quanser Aero between plant and controller: encoder quantization, filtered-difference rate estimation, seeded Gaussian noise, transport delay, amplifier saturation; all off by default (outputs = inputs)",
    variables: &VARIABLES,
    documentation: include_str!("daq.html"),
    states: &[],
    derivatives: &[],
    event_indicators: 0,
    directional_derivatives: false,
    clock: Some(SampleClock {
        vr: SAMPLE_CLOCK,
        name: "sample",
        description: "Ticks every sample_period: the measurement path samples its inputs at each tick; Model Exchange, and Co-Simulation with event mode (without it, every communication point is a sample). The ticks are also announced as time events (nextEventTime): an importer that does not activate the clock gets the same samples; activating it off a tick is an error",
        period: SAMPLE_PERIOD,
        clocked: &MEAS,
    }),
    // The paper's experiment: 50 s, the 1 ms communication step of its simulation.
    experiment: DefaultExperiment { start_time: 0.0, stop_time: 50.0, step_size: 1e-3 },
    reference: Some(crate::PAPER),
    units: crate::UNITS,
    ..ModelInfo::DEFAULT
};

/// xoshiro256** (Blackman and Vigna, 2018), seeded by splitmix64 as its authors recommend: a
/// few lines, no crate, and a state of four words that the FMU state can hold.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rng([u64; 4]);

impl Rng {
    fn seeded(seed: u64) -> Rng {
        let mut z = seed;
        Rng(core::array::from_fn(|_| {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        }))
    }

    fn next(&mut self) -> u64 {
        let s = &mut self.0;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Two independent standard normals by Box–Muller from two uniforms, u1 in (0, 1] (so the
    /// logarithm is finite) and u2 in [0, 1), each from the top 53 bits of a draw.
    fn normal_pair(&mut self) -> [f64; 2] {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        let u1 = ((self.next() >> 11) + 1) as f64 * SCALE;
        let u2 = (self.next() >> 11) as f64 * SCALE;
        let r = (-2.0 * libm::log(u1)).sqrt();
        let (s, c) = libm::sincos(TAU * u2);
        [r * c, r * s]
    }
}

/// Sample k as computed from the inputs at t_k and the committed state, before the delay: the
/// measured angles and rates, and the filter's rate estimate without noise (its next state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Sample {
    y: [f64; 4],
    rate_estimate: [f64; 2],
}

pub struct Daq {
    /// Indexed by value reference.
    v: [f64; N],
    drive: Drive,
    initialized: bool,
    /// Samples committed so far (k of the next sample); the delay line's position.
    count: f64,
    /// Model Exchange and event mode: the samples taken, on the schedule.
    schedule: SampleSchedule,
    /// Time of the last committed sample, and its measured angles and rate estimates: the
    /// filter's state.
    t_prev: f64,
    angle_prev: [f64; 2],
    rate_prev: [f64; 2],
    /// The standard normals of the next sample, drawn when the previous one was committed (or at
    /// the seed), and the generator after them.
    noise: [f64; 4],
    rng: Rng,
    /// The sample at the current time, from the last evaluation: what a commit takes. State,
    /// not a cache: a restored FMU state is not evaluated again before the step that commits it.
    pending: Sample,
    /// The measurements of the last `LINE` samples, sample j in slot j mod LINE.
    line: [[f64; 4]; LINE],
}

/// Layout of the hidden FMU state: flag, count, the schedule (t0, index), t_prev, angle_prev (2), rate_prev
/// (2), noise (4), the generator as eight 32-bit halves (exact in an f64), pending (6), line.
const HIDDEN_FIXED: usize = 1 + 4 + 2 + 2 + 4 + 8 + 6;
const HIDDEN: usize = HIDDEN_FIXED + 4 * LINE;

impl Default for Daq {
    fn default() -> Self {
        Self::new()
    }
}

impl Daq {
    pub fn new() -> Self {
        Daq {
            v: INFO.start_values().try_into().expect("one value per variable"),
            drive: Drive::CoSimulation,
            initialized: false,
            count: 0.0,
            schedule: SampleSchedule::start(0.0),
            t_prev: 0.0,
            angle_prev: [0.0; 2],
            rate_prev: [0.0; 2],
            noise: [0.0; 4],
            rng: Rng::seeded(0),
            pending: Sample::default(),
            line: [[0.0; 4]; LINE],
        }
    }

    fn r(&self, vr: u32) -> f64 {
        self.v[vr as usize]
    }

    fn set(&mut self, vr: u32, value: f64) {
        self.v[vr as usize] = value;
    }

    /// Model Exchange and FMI 3.0 Co-Simulation with Event Mode sample on the schedule after
    /// initialization; plain Co-Simulation at every communication point.
    fn sampled(&self) -> bool {
        self.drive != Drive::CoSimulation
    }

    fn noisy(&self) -> bool {
        self.r(NOISE_ANGLE_STD) > 0.0 || self.r(NOISE_RATE_STD) > 0.0
    }

    /// Four standard normals per sample, whichever noise is on, so that turning one of them on
    /// does not change the other's sequence. With both off the generator never advances.
    fn draw(&mut self) {
        if self.noisy() {
            let [a, b] = self.rng.normal_pair();
            let [c, d] = self.rng.normal_pair();
            self.noise = [a, b, c, d];
        }
    }

    /// The encoder reading of angle `x` with `counts` per revolution (0: exact).
    fn encoder(&self, x: f64, counts: f64) -> f64 {
        if counts == 0.0 {
            return x;
        }
        let resolution = TAU / counts;
        let c = x / resolution;
        let whole = if self.r(ENCODER_FLOOR) != 0.0 { c.floor() } else { c.round() };
        whole * resolution
    }

    fn counts(&self) -> [f64; 2] {
        let n = self.r(ENCODER_COUNTS);
        let yaw = self.r(YAW_ENCODER_COUNTS);
        [n, if yaw > 0.0 { yaw } else { n }]
    }

    /// Sample `count` at time t from the inputs and the committed state.
    fn sample(&self, t: f64) -> Sample {
        let x = TRUE.map(|vr| self.r(vr));
        let counts = self.counts();
        let (sa, sr) = (self.r(NOISE_ANGLE_STD), self.r(NOISE_RATE_STD));
        // Each effect is applied only when it is on: with all off every value is its input to the
        // bit (x + 0.0 would turn −0.0 into +0.0).
        let angle: [f64; 2] = core::array::from_fn(|i| {
            let noisy = if sa > 0.0 { x[i] + sa * self.noise[i] } else { x[i] };
            self.encoder(noisy, counts[i])
        });
        let cutoff = self.r(RATE_FILTER_CUTOFF);
        let rate_estimate: [f64; 2] = if cutoff == 0.0 {
            [x[2], x[3]]
        } else if self.count == 0.0 {
            // No previous reading to difference: the estimate starts at the true rate.
            [x[2], x[3]]
        } else {
            let dt = t - self.t_prev;
            if dt > 0.0 {
                let a = -libm::expm1(-TAU * cutoff * dt);
                core::array::from_fn(|i| self.rate_prev[i] + a * ((angle[i] - self.angle_prev[i]) / dt - self.rate_prev[i]))
            } else {
                // Two samples at one instant (an importer's repeated event): nothing to difference.
                self.rate_prev
            }
        };
        let rate: [f64; 2] = core::array::from_fn(|i| if sr > 0.0 { rate_estimate[i] + sr * self.noise[2 + i] } else { rate_estimate[i] });
        Sample { y: [angle[0], angle[1], rate[0], rate[1]], rate_estimate }
    }

    fn delay(&self) -> f64 {
        self.r(DELAY_SAMPLES)
    }

    /// What the outputs show at sample `count` with `pending` its own measurement: the
    /// measurement of sample count − d, or of the first sample while count < d.
    fn delayed(&self, pending: &Sample) -> [f64; 4] {
        let d = self.delay();
        if d == 0.0 || self.count == 0.0 {
            pending.y
        } else if self.count < d {
            self.line[0]
        } else {
            self.line[((self.count - d) % LINE as f64) as usize]
        }
    }

    /// Compute the sample at t and show it (through the delay line).
    fn evaluate(&mut self, t: f64) {
        let s = self.sample(t);
        let out = self.delayed(&s);
        self.pending = s;
        for (vr, y) in MEAS.into_iter().zip(out) {
            self.set(vr, y);
        }
    }

    /// Take the pending sample at time t: the filter, the delay line and the generator advance.
    fn commit(&mut self, t: f64) {
        let s = self.pending;
        self.line[(self.count % LINE as f64) as usize] = s.y;
        self.angle_prev = [s.y[0], s.y[1]];
        self.rate_prev = s.rate_estimate;
        self.t_prev = t;
        self.count += 1.0;
        self.draw();
    }

    fn pending_finite(&self) -> Result<(), StepFailure> {
        if self.pending.y.iter().chain(&self.pending.rate_estimate).all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(StepFailure("the measurement is not finite for the current inputs".into()))
        }
    }

    fn saturate(&mut self) {
        let limit = self.r(VOLTAGE_LIMIT);
        for (u, cmd) in U.into_iter().zip(U_CMD) {
            let c = self.r(cmd);
            // Not f64::clamp: no panic path for a bound that validation has not yet checked.
            self.set(u, if limit > 0.0 { c.max(-limit).min(limit) } else { c });
        }
    }
}

fn whole(x: f64, max: f64) -> bool {
    x >= 0.0 && x <= max && x == x.floor()
}

fn halves(rng: &Rng) -> [f64; 8] {
    core::array::from_fn(|i| ((rng.0[i / 2] >> (32 * (i % 2))) & 0xFFFF_FFFF) as f64)
}

fn from_halves(h: &[f64]) -> Rng {
    Rng(core::array::from_fn(|i| (h[2 * i] as u64) | ((h[2 * i + 1] as u64) << 32)))
}

impl Model for Daq {
    const INFO: &'static ModelInfo = &INFO;

    fn new() -> Self {
        Daq::new()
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
        (self.initialized && self.sampled()).then_some(&self.schedule)
    }

    fn validate(&self) -> Result<(), String> {
        let name = |vr: u32| VARIABLES[vr as usize].name;
        let period = self.r(SAMPLE_PERIOD);
        if !(period > 0.0) {
            return Err(format!("sample_period must be positive, is {period}"));
        }
        // voltage_limit, the cutoff and the noise levels are not negative by their declared
        // ranges, which the instance enforces.
        for (vr, max) in [(ENCODER_COUNTS, MAX_WHOLE), (YAW_ENCODER_COUNTS, MAX_WHOLE), (NOISE_SEED, MAX_WHOLE), (DELAY_SAMPLES, MAX_DELAY as f64)] {
            if !whole(self.r(vr), max) {
                return Err(format!("{} must be a whole number in [0, {max}], is {}", name(vr), self.r(vr)));
            }
        }
        Ok(())
    }

    fn update_parameters(&mut self) {
        if !self.initialized {
            // The first sample's noise comes from the seed; parameters are fixed after
            // initialization, so this runs only before it (and after a restore of such a state,
            // where it gives the same generator again).
            self.rng = Rng::seeded(self.r(NOISE_SEED) as u64);
            self.noise = [0.0; 4];
            self.draw();
        }
    }

    fn update_outputs(&mut self, t: f64) {
        self.saturate();
        // Co-Simulation samples whenever inputs are set at a communication point; during
        // initialization every mode computes its first sample that way. Sampled modes hold.
        if !(self.initialized && self.sampled()) {
            self.evaluate(t);
        }
    }

    fn exit_initialization(&mut self, t: f64) {
        self.initialized = true;
        self.schedule = SampleSchedule::start(t);
        // Sampled modes: the sample of initialization is the first one (as the controller's);
        // Co-Simulation commits it in the first doStep, with the inputs set at t0.
        if self.sampled() {
            self.commit(t);
        }
    }

    fn do_step(&mut self, t: f64, _h: f64) -> Result<(), StepFailure> {
        if !self.sampled() {
            // The instance refreshed the outputs (and `pending`) at t just before.
            self.pending_finite()?;
            self.commit(t);
        }
        Ok(())
    }

    fn event_update(&mut self, t: f64) -> Result<EventUpdate, StepFailure> {
        if !self.sampled() {
            return Ok(EventUpdate::default());
        }
        let period = self.r(SAMPLE_PERIOD);
        if self.schedule.due(t, period) {
            let before = (self.pending, MEAS.map(|vr| self.r(vr)), self.schedule);
            // First, so that a period time cannot resolve fails before anything changed.
            self.schedule.taken(t, period)?;
            self.evaluate(t);
            if let Err(e) = self.pending_finite() {
                // Leave everything as it was: the failure ends the simulation.
                self.pending = before.0;
                for (vr, y) in MEAS.into_iter().zip(before.1) {
                    self.set(vr, y);
                }
                self.schedule = before.2;
                return Err(e);
            }
            self.commit(t);
        }
        self.schedule.update(t, period)
    }

    fn save_hidden(&self, out: &mut Vec<f64>) {
        out.push(self.initialized as u8 as f64);
        out.extend_from_slice(&[self.count, self.schedule.t0, self.schedule.index, self.t_prev]);
        out.extend_from_slice(&self.angle_prev);
        out.extend_from_slice(&self.rate_prev);
        out.extend_from_slice(&self.noise);
        out.extend_from_slice(&halves(&self.rng));
        out.extend_from_slice(&self.pending.y);
        out.extend_from_slice(&self.pending.rate_estimate);
        for y in &self.line {
            out.extend_from_slice(y);
        }
    }

    fn check_hidden(&self, hidden: &[f64]) -> Result<(), String> {
        if hidden.len() != HIDDEN {
            return Err("malformed AeroDAQ state: wrong length".into());
        }
        let bad = |what: &str| Err(format!("malformed AeroDAQ state: {what}"));
        if !(hidden[0] == 0.0 || hidden[0] == 1.0) {
            return bad("initialized flag");
        }
        if !whole(hidden[1], MAX_WHOLE) || !whole(hidden[3], MAX_WHOLE) {
            return bad("sample counts");
        }
        // The bookkeeping and the noise of the next sample are finite whatever the inputs; the
        // filter's state, the pending sample and the delay line follow the inputs and may
        // overflow with absurd ones, as the outputs may (a sampled mode commits the sample of
        // initialization, which cannot fail), and a state this FMU saved must be accepted back.
        if hidden[2..5].iter().chain(&hidden[9..13]).any(|x| !x.is_finite()) {
            return bad("times or noise not finite");
        }
        let h = &hidden[13..21];
        if h.iter().any(|&x| !whole(x, u32::MAX as f64)) || h.iter().all(|&x| x == 0.0) {
            // xoshiro's all-zero state is a fixed point: never reached from a seed.
            return bad("noise generator");
        }
        Ok(())
    }

    fn restore_hidden(&mut self, hidden: &[f64]) {
        self.initialized = hidden[0] == 1.0;
        [self.count, self.schedule.t0, self.schedule.index, self.t_prev] = [hidden[1], hidden[2], hidden[3], hidden[4]];
        self.angle_prev = [hidden[5], hidden[6]];
        self.rate_prev = [hidden[7], hidden[8]];
        self.noise.copy_from_slice(&hidden[9..13]);
        self.rng = from_halves(&hidden[13..21]);
        self.pending.y.copy_from_slice(&hidden[21..25]);
        self.pending.rate_estimate.copy_from_slice(&hidden[25..27]);
        for (slot, chunk) in self.line.iter_mut().zip(hidden[HIDDEN_FIXED..].chunks_exact(4)) {
            slot.copy_from_slice(chunk);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference outputs: splitmix64's first from seed 0, and xoshiro256**'s first four from the
    /// state [1, 2, 3, 4] (worked by hand from the algorithm: 11520 = rotl(2·5, 7)·9, ...).
    #[test]
    fn generator_matches_the_reference_algorithms() {
        assert_eq!(Rng::seeded(0).0[0], 0xE220_A839_7B1D_CDAF);
        let mut r = Rng([1, 2, 3, 4]);
        assert_eq!([r.next(), r.next(), r.next(), r.next()], [11520, 0, 1509978240, 1215971899390074240]);
        assert_eq!(from_halves(&halves(&r)), r);
    }

    #[test]
    fn defaults_pass_everything_through() {
        let mut d = Daq::new();
        d.update_parameters();
        for (vr, x) in TRUE.into_iter().chain(U_CMD).zip([-0.0, 1e-300, -3.5, 7.25, -0.0, 1e3]) {
            d.set(vr, x);
        }
        d.update_outputs(0.0);
        for (out, inp) in MEAS.into_iter().chain(U).zip(TRUE.into_iter().chain(U_CMD)) {
            assert_eq!(d.r(out).to_bits(), d.r(inp).to_bits(), "{}", VARIABLES[out as usize].name);
        }
        assert_eq!(d.rng, Rng::seeded(0), "the generator does not run with the noise off");
    }

    #[test]
    fn whole_numbers_are_validated() {
        let mut d = Daq::new();
        assert_eq!(d.validate(), Ok(()));
        for (vr, bad) in [(ENCODER_COUNTS, 2048.5), (DELAY_SAMPLES, 101.0), (NOISE_SEED, 0.5), (SAMPLE_PERIOD, 0.0)] {
            let good = d.r(vr);
            d.set(vr, bad);
            assert!(d.validate().unwrap_err().contains(VARIABLES[vr as usize].name));
            d.set(vr, good);
        }
        // What the declared ranges exclude, which the instance refuses before validate runs.
        for (vr, bad) in [(DELAY_SAMPLES, -1.0), (DELAY_SAMPLES, 101.0), (VOLTAGE_LIMIT, -1.0), (NOISE_SEED, 1e17)] {
            assert!(VARIABLES[vr as usize].out_of_range(bad).is_some(), "{} = {bad}", VARIABLES[vr as usize].name);
        }
    }
}
