//! The classical fourth-order Runge–Kutta method in equal substeps chosen from an a priori
//! estimate of its local error, on fixed-size arrays: no heap allocation, no hidden step size,
//! and the end of the step is reached exactly.
//!
//! Why not an embedded pair: over one communication step the inputs are held, so the ODE is
//! autonomous and smooth, and its solution's derivatives are bounded by those of the
//! linearisation, y⁽ᵏ⁾ ≈ Jᵏ⁻¹ f. RK4's local error is then, to leading order, the first neglected
//! term of e^{hJ} − R(hJ) applied to f: |LE| ≈ h⁵ ‖J‖⁴ ‖f‖ / 120. With a cheap bound L of ‖J‖∞
//! this decides before any stage is evaluated how many substeps a step needs; at the 1–10 ms
//! steps importers use, one, i.e. the 4 evaluations of RK4 and nothing else. An embedded pair
//! would pay at least one more evaluation per step for an estimate that, at these steps, only
//! ever says "accept".

/// Tolerance and limits of one integration.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    /// Bound on the estimated local error of each substep, relative to max(1, ‖x‖∞).
    pub rtol: f64,
    /// Upper bound on the substeps of one call.
    pub max_substeps: u32,
}

/// Why an integration failed.
#[derive(Debug, Clone, PartialEq)]
pub enum SolverError {
    /// The state became NaN or infinite `t` seconds into the step.
    NonFinite {
        /// Time since the start of the step \[s\].
        t: f64,
    },
    /// The tolerance would need more substeps than allowed.
    TooManySteps {
        /// The substeps the error estimate asks for.
        needed: f64,
        /// `Tolerance::max_substeps`.
        max: u32,
    },
}

impl core::fmt::Display for SolverError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SolverError::NonFinite { t } => write!(f, "the state became non-finite near {t} s into the step"),
            SolverError::TooManySteps { needed, max } => {
                write!(f, "the step needs {needed:e} substeps for the tolerance, more than the {max} allowed")
            }
        }
    }
}

/// The estimate's leading term is a factor of about 2 above the error observed on the plant
/// (checked against a tight reference in the tests); the margin covers the nonlinear terms the
/// linearisation leaves out.
const SAFETY: f64 = 10.0;

/// ‖x‖∞, passing over a NaN as `f64::max` does, but by a plain comparison: `f64::max`'s NaN rule
/// costs a compare and a blend per element.
#[inline(always)]
fn norm<const N: usize>(x: &[f64; N]) -> f64 {
    x.iter().fold(0.0, |m, v| if v.abs() > m { v.abs() } else { m })
}

/// An autonomous right-hand side dx/dt = f(x) and a bound of ‖∂f/∂x‖∞ near x. A trait
/// rather than closures: its methods inline into a kernel compiled for more than the baseline
/// (`cpu`), where LLVM left a closure as a call compiled for the baseline.
pub trait Field<const N: usize> {
    /// dx/dt at x.
    fn f(&self, x: &[f64; N]) -> [f64; N];
    /// A bound of ‖∂f/∂x‖∞ near x, which sets the substep.
    fn lipschitz(&self, x: &[f64; N]) -> f64;
}

/// A field from two closures, for the tests: the models implement `Field` on their own types.
#[cfg(test)]
impl<const N: usize, F: Fn(&[f64; N]) -> [f64; N], L: Fn(&[f64; N]) -> f64> Field<N> for (F, L) {
    fn f(&self, x: &[f64; N]) -> [f64; N] {
        (self.0)(x)
    }
    fn lipschitz(&self, x: &[f64; N]) -> f64 {
        (self.1)(x)
    }
}

/// Integrate the autonomous `dx/dt = field.f(x)` over a span of `h`, updating `x` only on
/// success. `slope` is f(x), which callers usually have already. Returns the number of
/// substeps taken.
#[inline(always)]
pub fn integrate<const N: usize>(field: &impl Field<N>, h: f64, x: &mut [f64; N], slope: [f64; N], tol: Tolerance) -> Result<u32, SolverError> {
    let mut y = *x;
    let mut k1 = slope;
    let mut remaining = h;
    let mut taken = 0;
    while remaining > 0.0 {
        if !k1.iter().all(|v| v.is_finite()) {
            return Err(SolverError::NonFinite { t: h - remaining });
        }
        // Substeps of the rest of the step, from the estimate at the current point: the
        // allowed local error over the estimated error of one step of `remaining`.
        let l = field.lipschitz(&y);
        let allowed = tol.rtol * norm(&y).max(1.0) * (1.0 / SAFETY);
        let estimate = remaining.powi(5) * (l * l) * (l * l) * norm(&k1) * (1.0 / 120.0);
        let substeps = if estimate <= allowed { 1.0 } else { libm::pow(estimate / allowed, 0.2).ceil() };
        if !(substeps <= (tol.max_substeps - taken) as f64) {
            return Err(SolverError::TooManySteps { needed: substeps, max: tol.max_substeps });
        }
        let hs = if substeps == 1.0 { remaining } else { remaining / substeps };
        let k2 = field.f(&axpy(&y, 0.5 * hs, &k1));
        let k3 = field.f(&axpy(&y, 0.5 * hs, &k2));
        let k4 = field.f(&axpy(&y, hs, &k3));
        let sixth = hs * (1.0 / 6.0);
        for i in 0..N {
            y[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        taken += 1;
        if !y.iter().all(|v| v.is_finite()) {
            return Err(SolverError::NonFinite { t: h - remaining });
        }
        if substeps == 1.0 {
            break;
        }
        remaining -= hs;
        k1 = field.f(&y);
    }
    *x = y;
    Ok(taken)
}

fn axpy<const N: usize>(y: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    core::array::from_fn(|i| y[i] + a * k[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance { rtol: 1e-12, max_substeps: 1_000_000 };

    /// The tolerance bounds each substep's local error; over a long step the errors add up, and
    /// a tighter tolerance gives a proportionally smaller global error (RK4: rtol^(4/5)).
    #[test]
    fn exponential_decay_converges_with_the_tolerance() {
        let exact = (-6.0f64).exp();
        let error = |rtol: f64| {
            let mut x = [1.0];
            let n = integrate(&(|x: &[f64; 1]| [-2.0 * x[0]], |_: &[f64; 1]| 2.0), 3.0, &mut x, [-2.0], Tolerance { rtol, ..TOL }).unwrap();
            assert!(n > 100, "a 3 s step at |J| = 2 must be cut into substeps, took {n}");
            (x[0] - exact).abs()
        };
        let (coarse, fine) = (error(1e-12), error(1e-14));
        assert!(coarse < 1e-11, "{coarse}");
        assert!(fine < coarse / 20.0, "{fine} vs {coarse}");
    }

    #[test]
    fn harmonic_oscillator_nearly_independent_of_call_splitting() {
        let f = |x: &[f64; 2]| [x[1], -x[0]];
        let mut whole = [1.0, 0.0];
        integrate(&(f, |_: &[f64; 2]| 1.0), 10.0, &mut whole, f(&[1.0, 0.0]), TOL).unwrap();
        let mut pieces = [1.0, 0.0];
        for _ in 0..10_000 {
            let slope = f(&pieces);
            integrate(&(f, |_: &[f64; 2]| 1.0), 1e-3, &mut pieces, slope, TOL).unwrap();
        }
        // One call of 10 s takes substeps of about 6 ms; 1 ms steps are far inside the tolerance.
        assert!((whole[0] - 10f64.cos()).abs() < 5e-10, "{}", whole[0]);
        assert!((pieces[0] - 10f64.cos()).abs() < 1e-12, "{}", pieces[0]);
    }

    #[test]
    fn a_small_step_is_one_rk4_step() {
        // One classical RK4 step of x' = -x from 1 over h: 1 - h + h²/2 - h³/6 + h⁴/24.
        let h = 1e-3;
        let mut x = [1.0];
        assert_eq!(integrate(&(|x: &[f64; 1]| [-x[0]], |_: &[f64; 1]| 1.0), h, &mut x, [-1.0], TOL).unwrap(), 1);
        let rk4 = 1.0 - h + h * h / 2.0 - h * h * h / 6.0 + h * h * h * h / 24.0;
        assert!((x[0] - rk4).abs() <= 2.0 * f64::EPSILON, "{} vs {rk4}", x[0]);
    }

    #[test]
    fn blow_up_is_reported_and_leaves_state_untouched() {
        let mut x = [1.0];
        let r = integrate(&(|x: &[f64; 1]| [x[0] * x[0]], |x: &[f64; 1]| 2.0 * x[0].abs()), 2.0, &mut x, [1.0], Tolerance { max_substeps: 1000, ..TOL });
        assert!(r.is_err());
        assert_eq!(x, [1.0]);
    }
}
