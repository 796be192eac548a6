//! Do the C baselines compute what the Rust models compute? A timing comparison means nothing
//! otherwise. The plant baseline integrates with one RK4 step, as the Rust plant does at 1 ms
//! (its substep count comes from an error estimate; at 1 ms it is one), so they agree to
//! rounding, far inside the 1e-9 rad checked. The
//! controller baseline keeps the Rust code's order of operations, so it should agree to
//! rounding (in practice to the bit).

use crate::abi::{Api, ValueReference};
use crate::fmu::{CFmu, CONTROLLER, DirectFmu, Fmu, Model, PLANT, check, library_guid};
use aero_models::{controller as ctl, helicopter as heli};

/// Communication step of every comparison and of the bench.
pub const H: f64 = 1e-3;
/// Largest difference of plant outputs (rad, rad/s) the C baseline may show.
pub const PLANT_TOLERANCE: f64 = 1e-9;
/// Largest relative difference of controller readings the C baseline may show.
pub const CONTROLLER_TOLERANCE: f64 = 1e-9;
/// Below this magnitude differences count as absolute (a voltage crossing zero).
const RELATIVE_FLOOR: f64 = 1e-6;

/// What the comparisons read from a controller at each communication point: q(u), the nine
/// estimates and the two integrals.
pub const READINGS: [ValueReference; 13] = [
    ctl::U[0], ctl::U[1],
    ctl::HAT[0], ctl::HAT[1], ctl::HAT[2], ctl::HAT[3], ctl::HAT[4], ctl::HAT[5], ctl::HAT[6], ctl::HAT[7], ctl::HAT[8],
    ctl::Z_TRACK, ctl::U_TOTAL,
];

/// Quantization intervals of the paper's scenario with l = 1, so that eq. (8) is exercised.
pub const QUANTIZED: [(ValueReference, f64); 2] = [(ctl::L[0], 1.0), (ctl::L[1], 1.0)];

/// Smooth, varying plant inputs (V).
pub fn plant_inputs(t: f64) -> [f64; 2] {
    [8.0 + 4.0 * (0.5 * t).sin(), 6.0 + 3.0 * (0.3 * t).cos()]
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(RELATIVE_FLOOR)
}

/// The larger of two differences; unlike `f64::max`, a NaN wins and stays.
fn larger(a: f64, b: f64) -> f64 {
    if b.is_nan() || b > a { b } else { a }
}

fn worst<const N: usize>(a: &[f64; N], b: &[f64; N], measure: fn(f64, f64) -> f64) -> f64 {
    a.iter().zip(b).map(|(&x, &y)| measure(x, y)).fold(0.0, larger)
}

fn absolute(a: f64, b: f64) -> f64 {
    (a - b).abs()
}

/// Start a plant with the inputs of t = 0 set during initialization.
pub fn plant_init() -> Vec<(ValueReference, f64)> {
    let u = plant_inputs(0.0);
    vec![(heli::U1, u[0]), (heli::U2, u[1])]
}

fn plant_step(plant: &mut impl Fmu, k: usize) -> Result<[f64; 4], String> {
    let t = k as f64 * H;
    check(plant.set_real(PLANT.inputs, &plant_inputs(t)), "fmi2SetReal")?;
    check(plant.do_step(t, H), "fmi2DoStep")?;
    let mut y = [0.0; 4];
    check(plant.get_real(PLANT.outputs, &mut y), "fmi2GetReal")?;
    Ok(y)
}

/// Largest difference of the four plant outputs over `steps` steps of the inputs
/// [`plant_inputs`].
pub fn plant_difference(a: &mut impl Fmu, b: &mut impl Fmu, steps: usize) -> Result<f64, String> {
    let mut largest = 0.0;
    for k in 0..steps {
        largest = larger(largest, worst(&plant_step(a, k)?, &plant_step(b, k)?, absolute));
    }
    Ok(largest)
}

/// One communication point of the main job's order (experiment/cosim.py): plant outputs to
/// the controller, its readings, q(u) to the plant.
fn sample_controller(controller: &mut impl Fmu, y: &[f64; 4]) -> Result<[f64; 13], String> {
    check(controller.set_real(CONTROLLER.inputs, y), "fmi2SetReal")?;
    let mut r = [0.0; 13];
    check(controller.get_real(&READINGS, &mut r), "fmi2GetReal")?;
    Ok(r)
}

fn read_plant(plant: &mut impl Fmu) -> Result<[f64; 4], String> {
    let mut y = [0.0; 4];
    check(plant.get_real(PLANT.outputs, &mut y), "fmi2GetReal")?;
    Ok(y)
}

fn close_loop(plant: &mut impl Fmu, readings: &[f64; 13], t: f64) -> Result<(), String> {
    check(plant.set_real(PLANT.inputs, &readings[..2]), "fmi2SetReal")?;
    check(plant.do_step(t, H), "fmi2DoStep")
}

/// Largest relative difference of the readings of `test` from those of `reference`, both
/// fed the outputs of `plant` in closed loop with `reference`, over `steps` steps.
pub fn controller_difference(test: &mut impl Fmu, reference: &mut impl Fmu, plant: &mut impl Fmu, steps: usize) -> Result<f64, String> {
    let mut largest = 0.0;
    for k in 0..steps {
        let t = k as f64 * H;
        let y = read_plant(plant)?;
        let expected = sample_controller(reference, &y)?;
        largest = larger(largest, worst(&sample_controller(test, &y)?, &expected, relative));
        close_loop(plant, &expected, t)?;
        check(reference.do_step(t, H), "fmi2DoStep")?;
        check(test.do_step(t, H), "fmi2DoStep")?;
    }
    Ok(largest)
}

/// Two closed loops, each its own plant and controller: the largest difference of the plant
/// outputs and the largest relative difference of the controller readings over `steps` steps.
pub fn loop_difference(
    (plant_a, controller_a): (&mut impl Fmu, &mut impl Fmu),
    (plant_b, controller_b): (&mut impl Fmu, &mut impl Fmu),
    steps: usize,
) -> Result<(f64, f64), String> {
    let (mut states, mut readings) = (0.0, 0.0);
    for k in 0..steps {
        let t = k as f64 * H;
        let (ya, yb) = (read_plant(plant_a)?, read_plant(plant_b)?);
        states = larger(states, worst(&ya, &yb, absolute));
        let (ra, rb) = (sample_controller(controller_a, &ya)?, sample_controller(controller_b, &yb)?);
        readings = larger(readings, worst(&ra, &rb, relative));
        close_loop(plant_a, &ra, t)?;
        check(controller_a.do_step(t, H), "fmi2DoStep")?;
        close_loop(plant_b, &rb, t)?;
        check(controller_b.do_step(t, H), "fmi2DoStep")?;
    }
    Ok((states, readings))
}

/// The controller's measured inputs along `n` steps of the closed loop of the Rust models
/// with default parameters, one row of four per communication point: plausible values for
/// the bench to feed the controller.
pub fn closed_loop_inputs(n: usize) -> Result<Vec<f64>, String> {
    let mut plant = DirectFmu::<aero_models::Helicopter>::start(&[])?;
    let mut controller = DirectFmu::<aero_models::Controller>::start(&[])?;
    let mut rows = Vec::with_capacity(4 * n);
    for k in 0..n {
        let y = read_plant(&mut plant)?;
        rows.extend_from_slice(&y);
        let r = sample_controller(&mut controller, &y)?;
        close_loop(&mut plant, &r, k as f64 * H)?;
        check(controller.do_step(k as f64 * H, H), "fmi2DoStep")?;
    }
    Ok(rows)
}

/// Every comparison, for the bench's opening check and the tests.
#[derive(Debug)]
pub struct Agreement {
    pub steps: usize,
    /// C plant vs Rust plant, largest output difference.
    pub plant_c: f64,
    /// The shared library's plant vs the Rust plant (the same code: 0).
    pub plant_library: Option<f64>,
    /// C controller vs Rust controller (l = 1), fed the same closed loop.
    pub controller_c: f64,
    /// The shared library's controller vs the Rust controller (the same code: 0).
    pub controller_library: Option<f64>,
    /// All-C closed loop vs all-Rust closed loop (l = 0): plant outputs, controller readings.
    pub loop_c: (f64, f64),
}

fn c_plant() -> Result<CFmu, String> {
    CFmu::start((PLANT.baseline)(), PLANT.baseline_guid, &plant_init())
}

fn c_controller(init: &[(ValueReference, f64)]) -> Result<CFmu, String> {
    CFmu::start((CONTROLLER.baseline)(), CONTROLLER.baseline_guid, init)
}

fn library(api: Api, model: &Model, init: &[(ValueReference, f64)]) -> Result<CFmu, String> {
    CFmu::start(api, &library_guid(model), init)
}

impl Agreement {
    /// Run every comparison over `steps` steps; `library` (the .so's table) adds the checks
    /// that the library computes what the linked Rust code computes.
    pub fn measure(steps: usize, library_api: Option<Api>) -> Result<Agreement, String> {
        let rust_plant = || DirectFmu::<aero_models::Helicopter>::start(&plant_init());
        let rust_controller = |init: &[(ValueReference, f64)]| DirectFmu::<aero_models::Controller>::start(init);
        let plant_c = plant_difference(&mut c_plant()?, &mut rust_plant()?, steps)?;
        let controller_c = controller_difference(&mut c_controller(&QUANTIZED)?, &mut rust_controller(&QUANTIZED)?, &mut rust_plant()?, steps)?;
        let loop_c = loop_difference((&mut c_plant()?, &mut c_controller(&[])?), (&mut rust_plant()?, &mut rust_controller(&[])?), steps)?;
        let (plant_library, controller_library) = match library_api {
            Some(api) => (
                Some(plant_difference(&mut library(api, &PLANT, &plant_init())?, &mut rust_plant()?, steps)?),
                Some(controller_difference(&mut library(api, &CONTROLLER, &QUANTIZED)?, &mut rust_controller(&QUANTIZED)?, &mut rust_plant()?, steps)?),
            ),
            None => (None, None),
        };
        Ok(Agreement { steps, plant_c, plant_library, controller_c, controller_library, loop_c })
    }

    /// Every difference within its bound; the error lists those that are not.
    pub fn verify(&self) -> Result<(), String> {
        let mut failures = Vec::new();
        let mut bound = |what: &str, value: f64, limit: f64| {
            // A NaN difference must fail too.
            if value.is_nan() || value > limit {
                failures.push(format!("{what}: {value:e} > {limit:e}"));
            }
        };
        bound("C plant vs Rust plant (rad, rad/s)", self.plant_c, PLANT_TOLERANCE);
        bound("C controller vs Rust controller (relative)", self.controller_c, CONTROLLER_TOLERANCE);
        bound("C loop vs Rust loop, plant outputs", self.loop_c.0, PLANT_TOLERANCE);
        bound("C loop vs Rust loop, controller readings (relative)", self.loop_c.1, CONTROLLER_TOLERANCE);
        // The library is the code linked here: any difference means a stale or foreign build.
        if let Some(d) = self.plant_library {
            bound("library plant vs Rust plant (a stale build?)", d, 0.0);
        }
        if let Some(d) = self.controller_library {
            bound("library controller vs Rust controller (a stale build?)", d, 0.0);
        }
        if failures.is_empty() { Ok(()) } else { Err(format!("the implementations disagree over {} steps: {}", self.steps, failures.join("; "))) }
    }

    pub fn summary(&self) -> String {
        let lib = |d: Option<f64>| d.map_or("not compared".to_string(), |d| format!("{d:.1e}"));
        format!(
            "agreement over {} steps of {H} s: C plant (RK4) vs Rust plant {:.1e} rad; C controller vs Rust (l = 1) {:.1e} relative; \
             all-C loop vs all-Rust loop {:.1e} rad, {:.1e} relative; library vs linked Rust: plant {}, controller {}",
            self.steps, self.plant_c, self.controller_c, self.loop_c.0, self.loop_c.1, lib(self.plant_library), lib(self.controller_library)
        )
    }
}
