//! An error-controlled explicit Runge–Kutta integrator (Dormand–Prince 5(4)) on fixed-size
//! arrays: no heap allocation, lands exactly on the requested end time, and carries its step
//! size from one call to the next so that the result hardly depends on how an importer cuts
//! the time axis into communication steps.

/// Tolerances and limits of one integration.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
    /// Upper bound on accepted plus rejected steps in one call.
    pub max_steps: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SolverError {
    NonFinite { t: f64 },
    StepTooSmall { t: f64, h: f64 },
    TooManySteps { t: f64 },
}

impl core::fmt::Display for SolverError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SolverError::NonFinite { t } => write!(f, "the state became non-finite near t = {t}"),
            SolverError::StepTooSmall { t, h } => write!(f, "step size {h:e} too small at t = {t}"),
            SolverError::TooManySteps { t } => write!(f, "too many integrator steps, stopped at t = {t}"),
        }
    }
}

// Dormand & Prince (1980) coefficients.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order weights (equal to the last row of A: first same as last).
const B5: [f64; 7] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0];
/// Difference between the 5th- and the embedded 4th-order weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Integrate `dx/dt = f(t, x)` from `t0` to `t1`, updating `x` in place only on success.
/// `slope` is f(t0, x), which callers usually have already. `h` is the step size to try
/// first; on return it holds the step size to try next time. Returns the number of accepted
/// steps.
pub fn integrate<const N: usize>(
    mut f: impl FnMut(f64, &[f64; N]) -> [f64; N],
    t0: f64,
    t1: f64,
    x: &mut [f64; N],
    slope: [f64; N],
    h: &mut f64,
    tol: Tolerance,
) -> Result<usize, SolverError> {
    let span = t1 - t0;
    if span <= 0.0 {
        return Ok(0);
    }
    let mut t = t0;
    let mut y = *x;
    let mut step = if h.is_finite() && *h > 0.0 { *h } else { span.min(1e-3) };
    let mut accepted = 0;
    let mut tries = 0;
    let mut k = [[0.0; N]; 7];
    k[0] = slope;
    loop {
        let remaining = t1 - t;
        // Land exactly on t1: take the remainder when the next step would reach or nearly
        // reach it, and do not let that shortened step shrink the step carried forward.
        let last = step >= remaining * (1.0 - 1e-12);
        let this = if last { remaining } else { step };
        if this <= 16.0 * f64::EPSILON * t.abs().max(span) {
            return Err(SolverError::StepTooSmall { t, h: this });
        }
        tries += 1;
        if tries > tol.max_steps {
            return Err(SolverError::TooManySteps { t });
        }
        for s in 1..7 {
            let mut ys = y;
            for i in 0..N {
                let mut acc = 0.0;
                for j in 0..s {
                    acc += A[s][j] * k[j][i];
                }
                ys[i] += this * acc;
            }
            k[s] = f(t + C[s] * this, &ys);
        }
        let mut y_new = y;
        let mut err = 0.0;
        for i in 0..N {
            let mut acc = 0.0;
            let mut e = 0.0;
            for s in 0..7 {
                acc += B5[s] * k[s][i];
                e += E[s] * k[s][i];
            }
            y_new[i] += this * acc;
            let scale = tol.atol + tol.rtol * y[i].abs().max(y_new[i].abs());
            err += (this * e / scale).powi(2);
        }
        let err = (err / N as f64).sqrt();
        if !err.is_finite() || y_new.iter().any(|v| !v.is_finite()) {
            // Treat as a rejected step with a strong reduction; give up if it persists.
            step = this * 0.1;
            if y.iter().any(|v| !v.is_finite()) {
                return Err(SolverError::NonFinite { t });
            }
            continue;
        }
        // Standard step-size controller with safety factor and limited change.
        let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
        if err <= 1.0 {
            t = if last { t1 } else { t + this };
            y = y_new;
            k[0] = k[6]; // first same as last
            accepted += 1;
            if !last || this >= step * (1.0 - 1e-12) {
                step = this * factor;
            }
            if last {
                *x = y;
                *h = step;
                return Ok(accepted);
            }
        } else {
            step = this * factor.min(1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: Tolerance = Tolerance { rtol: 1e-12, atol: 1e-14, max_steps: 100_000 };

    #[test]
    fn exponential_decay_is_exact_to_tolerance() {
        let mut x = [1.0];
        let mut h = 0.0;
        integrate(|_, x| [-2.0 * x[0]], 0.0, 3.0, &mut x, [-2.0], &mut h, TOL).unwrap();
        assert!((x[0] - (-6.0f64).exp()).abs() < 1e-12);
    }

    #[test]
    fn harmonic_oscillator_independent_of_call_splitting() {
        let f = |_: f64, x: &[f64; 2]| [x[1], -x[0]];
        let mut whole = [1.0, 0.0];
        let mut h = 0.0;
        let slope = f(0.0, &whole);
        integrate(f, 0.0, 10.0, &mut whole, slope, &mut h, TOL).unwrap();
        let mut pieces = [1.0, 0.0];
        let mut h = 0.0;
        for k in 0..10_000 {
            let t = k as f64 * 1e-3;
            let slope = f(t, &pieces);
            integrate(f, t, t + 1e-3, &mut pieces, slope, &mut h, TOL).unwrap();
        }
        for (a, b) in whole.iter().zip(pieces) {
            assert!((a - b).abs() < 1e-10, "{a} vs {b}");
        }
        assert!((whole[0] - 10f64.cos()).abs() < 1e-10);
    }

    #[test]
    fn blow_up_is_reported_and_leaves_state_untouched() {
        let mut x = [1.0];
        let mut h = 0.0;
        let tol = Tolerance { max_steps: 1000, ..TOL };
        let r = integrate(|_, x| [x[0] * x[0]], 0.0, 2.0, &mut x, [1.0], &mut h, tol);
        assert!(r.is_err());
        assert_eq!(x, [1.0]);
    }
}
