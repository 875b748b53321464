//! The co-simulation integrator: Dormand–Prince 5(4) with an embedded error estimate, step-size
//! control and first-same-as-last, on a fixed-size state. No allocation.

/// Why an integration stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop<E> {
    /// The derivative could not be evaluated at time `t`.
    Derivative { t: f64, error: E },
    /// The step size fell below what the time resolves, or the step budget ran out.
    StepSize { t: f64, h: f64 },
}

/// Dormand & Prince (1980), RK5(4)7M (row s of A: the weights of k[0..=s]).
const C: [f64; 6] = [1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 6] = [
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// The fifth-order solution minus the embedded fourth-order one.
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

/// `Σ_j weights[j]·k[j]`, component by component.
#[inline(always)]
fn combination<const N: usize>(weights: &[f64], k: &[[f64; N]]) -> [f64; N] {
    let mut sum = [0.0; N];
    for (weight, row) in weights.iter().zip(k) {
        for (total, value) in sum.iter_mut().zip(row) {
            *total += weight * value;
        }
    }
    sum
}

/// The most steps one call may take: far beyond any communication step the model meets.
const MAX_STEPS: usize = 1_000_000;

/// Integrates `y` from `t0` to `t1` with the derivative `f`, each step accepted when
/// `error_norm(estimate, y_old, y_new) ≤ 1`. `h` is the first step tried and, on return, the
/// step to try next. Returns the number of steps taken.
pub fn integrate<const N: usize, E>(
    mut f: impl FnMut(f64, &[f64; N]) -> Result<[f64; N], E>,
    (t0, t1): (f64, f64),
    y: &mut [f64; N],
    h: &mut f64,
    error_norm: impl Fn(&[f64; N], &[f64; N], &[f64; N]) -> f64,
) -> Result<usize, Stop<E>> {
    let span = t1 - t0;
    let mut t = t0;
    // The step the error control asks for; a step is shorter only where the span ends.
    let mut proposal = if *h > 0.0 && h.is_finite() { *h } else { span };
    let mut k = [[0.0; N]; 7];
    k[0] = f(t, y).map_err(|error| Stop::Derivative { t, error })?;
    let mut steps = 0;
    while t < t1 {
        if steps == MAX_STEPS {
            return Err(Stop::StepSize { t, h: proposal });
        }
        // The rest of the span in equal steps no longer than the proposal: no long step
        // followed by a short one, and the long one more often rejected.
        let rest = t1 - t;
        let count = (rest / proposal * (1.0 - 1e-12)).ceil().max(1.0);
        let last = count <= 1.0;
        let step = if last { rest } else { rest / count };
        let mut stage = [0.0; N];
        for s in 0..6 {
            let increment = combination(&A[s][..=s], &k[..=s]);
            for (i, value) in stage.iter_mut().enumerate() {
                *value = y[i] + step * increment[i];
            }
            // The last step's end is the span's end exactly (the solution is placed there).
            let end = if last { t1 } else { t + step };
            let at = if s >= 4 { end } else { t + C[s] * step };
            k[s + 1] = f(at, &stage).map_err(|error| Stop::Derivative { t: at, error })?;
        }
        // `stage` is now the fifth-order solution (A's last row is its weights).
        let estimate = combination(&E, &k).map(|e| step * e);
        let finite = stage.iter().chain(&estimate).all(|v| v.is_finite());
        let norm = if finite { error_norm(&estimate, y, &stage) } else { f64::NAN };
        // A non-finite estimate is a step far too long.
        let factor = match norm {
            n if n.is_nan() => 0.2,
            n if n > 0.0 => (0.9 * n.powf(-0.2)).clamp(0.2, 5.0),
            _ => 5.0,
        };
        if norm <= 1.0 {
            t = if last { t1 } else { t + step };
            *y = stage;
            k[0] = k[6];
            steps += 1;
            // A step cut short by the span's end says nothing against the proposal.
            proposal = if last { proposal.max(step * factor) } else { step * factor };
        } else {
            proposal = step * factor.min(1.0);
            let resolvable = proposal > 1e-14 * t.abs().max(span);
            if !resolvable {
                return Err(Stop::StepSize { t, h: proposal });
            }
        }
    }
    *h = proposal;
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn relative(tolerance: f64) -> impl Fn(&[f64; 2], &[f64; 2], &[f64; 2]) -> f64 {
        move |e, a, b| {
            (0..2).map(|i| e[i].abs() / (tolerance * (1e-3 + a[i].abs().max(b[i].abs())))).fold(0.0, f64::max)
        }
    }

    /// An oscillator y'' = −ω²y over ten periods: error at the tolerance's order, and steps
    /// fewer at a looser one.
    #[test]
    fn integrates_an_oscillator_to_its_tolerance() {
        let omega = 2.0 * std::f64::consts::PI * 50.0;
        let run = |tolerance: f64| {
            let mut y = [1.0, 0.0];
            let mut h = 1e-3;
            let steps = integrate::<2, ()>(
                |_, y| Ok([y[1], -omega * omega * y[0]]),
                (0.0, 0.2),
                &mut y,
                &mut h,
                relative(tolerance),
            )
            .unwrap();
            ((y[0] - (omega * 0.2).cos()).abs(), steps)
        };
        let (tight_error, tight_steps) = run(1e-10);
        let (loose_error, loose_steps) = run(1e-5);
        assert!(tight_error < 1e-7, "{tight_error:e}");
        assert!(loose_error < 1e-2 && loose_error > tight_error, "{loose_error:e}");
        assert!(loose_steps < tight_steps / 4, "{loose_steps} vs {tight_steps}");
    }

    #[test]
    fn lands_on_the_end_and_reports_failures() {
        let mut y = [0.0, 1.0];
        let mut h = 0.3;
        integrate::<2, ()>(|_, y| Ok([y[1], 0.0]), (0.0, 1.0), &mut y, &mut h, relative(1e-8)).unwrap();
        assert!((y[0] - 1.0).abs() < 1e-15, "{y:?}");
        let failing = integrate::<2, &str>(
            |t, y| if t > 0.5 { Err("beyond") } else { Ok([y[1], 0.0]) },
            (0.0, 1.0),
            &mut [0.0, 1.0],
            &mut 0.1,
            relative(1e-8),
        );
        assert!(matches!(failing, Err(Stop::Derivative { error: "beyond", .. })));
        // Non-finite derivatives past t = 0.5: the step shrinks to nothing there.
        let blowing_up = integrate::<2, ()>(
            |t, y| Ok([if t > 0.5 { f64::NAN } else { y[1] }, 0.0]),
            (0.0, 1.0),
            &mut [1.0, 0.0],
            &mut 0.1,
            relative(1e-8),
        );
        assert!(matches!(blowing_up, Err(Stop::StepSize { .. })), "{blowing_up:?}");
    }
}
