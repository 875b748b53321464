//! The co-simulation integrator: an explicit Runge–Kutta pair with an embedded error estimate,
//! step-size control and first-same-as-last, on a fixed-size state. No allocation.
//!
//! Verner's 6(5) pair, not Dormand–Prince 5(4): for the elastic rig its sixth order takes each
//! 1 ms communication step in one step at a tolerance where Dormand–Prince needs two, nine
//! derivatives a step instead of thirteen, and is more accurate there.

/// Why an integration stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop<E> {
    /// The derivative could not be evaluated at time `t`.
    Derivative { t: f64, error: E },
    /// The step size fell below what the time resolves.
    StepSize { t: f64, h: f64 },
    /// [`MAX_STEPS`] steps did not reach the span's end.
    Budget { t: f64 },
}

/// Verner's "most efficient" 6(5) pair (RKV65.IIIXb, 9 stages, the last the next step's
/// first): row s of A holds the weights of k[0..=s] for stage s + 1, C the stages' nodes.
const STAGES: usize = 9;
const C: [f64; STAGES - 1] =
    [3.0 / 50.0, 1439.0 / 15000.0, 1439.0 / 10000.0, 4973.0 / 10000.0, 389.0 / 400.0, 1999.0 / 2000.0, 1.0, 1.0];
#[allow(clippy::excessive_precision)]
const A: [[f64; STAGES - 1]; STAGES - 1] = [
    [0.6e-1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        0.1923996296296296296296296296296296296296e-1,
        0.7669337037037037037037037037037037037037e-1,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [0.35975e-1, 0.0, 0.107925, 0.0, 0.0, 0.0, 0.0, 0.0],
    [
        1.318683415233148260919747276431735612861,
        0.0,
        -5.042058063628562225427761634715637693344,
        4.220674648395413964508014358283902080483,
        0.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        -41.87259166432751461803757780644346812905,
        0.0,
        159.4325621631374917700365669070346830453,
        -122.1192135650100309202516203389242140663,
        5.531743066200053768252631238332999150076,
        0.0,
        0.0,
        0.0,
    ],
    [
        -54.43015693531650433250642051294142461271,
        0.0,
        207.0672513650184644273657173866509835987,
        -158.6108137845899991828742424365058599469,
        6.991816585950242321992597280791793907096,
        -0.1859723106220323397765171799549294623692e-1,
        0.0,
        0.0,
    ],
    [
        -54.66374178728197680241215648050386959351,
        0.0,
        207.9528062553893734515824816699834244238,
        -159.2889574744995071508959805871426654216,
        7.018743740796944434698170760964252490817,
        -0.1833878590504572306472782005141738268361e-1,
        -0.5119484997882099077875432497245168395840e-3,
        0.0,
    ],
    // The sixth-order solution's weights.
    [
        0.3438957868357036009278820124728322386520e-1,
        0.0,
        0.0,
        0.2582624555633503404659558098586120858767,
        0.4209371189673537150642551514069801967032,
        4.405396469669310170148836816197095664891,
        -176.4831190242986576151740942499002125029,
        172.3641334014150730294022582711902413315,
    ],
];
/// The sixth-order solution minus the embedded fifth-order one.
#[allow(clippy::excessive_precision)]
const E: [f64; STAGES] = [
    0.3438957868357036009278820124728322386520e-1 - 0.4909967648382489730906854927971225836479e-1,
    0.0,
    0.0,
    0.2582624555633503404659558098586120858767 - 0.2251112229516524153401395320539875329485,
    0.4209371189673537150642551514069801967032 - 0.4694682253029562039431948525047387412553,
    4.405396469669310170148836816197095664891 - 0.8065792249988867707634161808995217981443,
    -176.4831190242986576151740942499002125029,
    172.3641334014150730294022582711902413315 + 0.6071194891777959797672951465256217122488,
    -0.5686113944047569241147603178766138153594e-1,
];
/// The error estimate's order in the step: the step scales as its inverse root.
const ESTIMATE_ORDER: f64 = 6.0;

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

/// The most steps one call may take: 100 s of the elastic rig's motion at its usual 1 ms steps,
/// and a fraction of a second of computing: a communication step of 1e308 s ends in an error,
/// not a hang.
pub const MAX_STEPS: usize = 100_000;

/// Integrates `y` from `t0` to `t1` with the derivative `f(t, y, candidate, dy)` (written into
/// `dy`, in place: no copy of the result), each step accepted when
/// `error_norm(estimate, y_old, y_new) ≤ 1`. `candidate` is true at the stage
/// whose state is the step's solution (the first stage of the next step): a caller that needs
/// more than the derivative at the solution computes it there only. `h` is the first step
/// tried and, on return, the step to try next. Returns the number of steps taken.
#[inline(always)]
pub fn integrate<const N: usize, E>(
    mut f: impl FnMut(f64, &[f64; N], bool, &mut [f64; N]) -> Result<(), E>,
    (t0, t1): (f64, f64),
    y: &mut [f64; N],
    h: &mut f64,
    error_norm: impl Fn(&[f64; N], &[f64; N], &[f64; N]) -> f64,
) -> Result<usize, Stop<E>> {
    let span = t1 - t0;
    let mut t = t0;
    // The step the error control asks for; a step is shorter only where the span ends.
    let mut proposal = if *h > 0.0 && h.is_finite() { *h } else { span };
    let mut k = [[0.0; N]; STAGES];
    f(t, y, false, &mut k[0]).map_err(|error| Stop::Derivative { t, error })?;
    let mut steps = 0;
    while t < t1 {
        if steps == MAX_STEPS {
            return Err(Stop::Budget { t });
        }
        // The rest of the span in equal steps no longer than the proposal: no long step
        // followed by a short one, and the long one more often rejected.
        let rest = t1 - t;
        let count = (rest / proposal * (1.0 - 1e-12)).ceil().max(1.0);
        let last = count <= 1.0;
        let step = if last { rest } else { rest / count };
        let mut stage = [0.0; N];
        for s in 0..STAGES - 1 {
            let increment = combination(&A[s][..=s], &k[..=s]);
            for (i, value) in stage.iter_mut().enumerate() {
                *value = y[i] + step * increment[i];
            }
            // The last step's end is the span's end exactly (the solution is placed there).
            let end = if last { t1 } else { t + step };
            let at = if C[s] == 1.0 { end } else { t + C[s] * step };
            f(at, &stage, s == STAGES - 2, &mut k[s + 1]).map_err(|error| Stop::Derivative { t: at, error })?;
        }
        // `stage` is now the solution (A's last row is its weights).
        let estimate = combination(&E, &k).map(|e| step * e);
        let finite = stage.iter().chain(&estimate).all(|v| v.is_finite());
        let norm = if finite { error_norm(&estimate, y, &stage) } else { f64::NAN };
        // A non-finite estimate is a step far too long.
        let factor = match norm {
            n if n.is_nan() => 0.2,
            n if n > 0.0 => (0.9 * n.powf(-1.0 / ESTIMATE_ORDER)).clamp(0.2, 5.0),
            _ => 5.0,
        };
        if norm <= 1.0 {
            t = if last { t1 } else { t + step };
            *y = stage;
            k[0] = k[STAGES - 1];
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
                |_, y, _, dy| {
                    *dy = [y[1], -omega * omega * y[0]];
                    Ok(())
                },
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

    /// The tableau's order conditions, so that a coefficient copied wrong shows: each row of A
    /// sums to its node; the weights b integrate polynomials exactly to degree 5 and satisfy
    /// the elementary-differential conditions tried (order 6); the embedded weights to degree 4
    /// (order 5), and not to degree 5, or there would be no estimate.
    #[test]
    fn the_tableau_meets_its_order_conditions() {
        // The sums cancel terms of up to 3e4 (the weights reach ±207): rounding of that order.
        let close = |a: f64, b: f64, what: &str| assert!((a - b).abs() < 1e-11, "{what}: {a} vs {b}");
        // Nodes of stages 1..=9 and A as a full matrix (row i: stage i's weights).
        let c: Vec<f64> = std::iter::once(0.0).chain(C).collect();
        let a = |i: usize, j: usize| if i == 0 || j >= i { 0.0 } else { A[i - 1][j] };
        for (i, node) in c.iter().enumerate().skip(1) {
            close((0..i).map(|j| a(i, j)).sum(), *node, &format!("row {i}"));
        }
        let b: Vec<f64> = (0..STAGES).map(|j| a(STAGES - 1, j)).collect();
        let embedded: Vec<f64> = (0..STAGES).map(|j| b[j] - E[j]).collect();
        let moment = |w: &[f64], k: i32| (0..STAGES).map(|i| w[i] * c[i].powi(k)).sum::<f64>();
        for k in 0..6 {
            close(moment(&b, k), 1.0 / f64::from(k + 1), &format!("b, degree {k}"));
        }
        for k in 0..5 {
            close(moment(&embedded, k), 1.0 / f64::from(k + 1), &format!("embedded, degree {k}"));
        }
        assert!((moment(&embedded, 5) - 1.0 / 6.0).abs() > 1e-6, "the embedded pair differs at order six");
        // Σ b·(A·v) for v = c, c², A·c, …: trees of orders 3 to 6.
        let times_a =
            |v: &[f64]| -> Vec<f64> { (0..STAGES).map(|i| (0..STAGES).map(|j| a(i, j) * v[j]).sum()).collect() };
        let weighted = |w: &[f64], v: &[f64]| (0..STAGES).map(|i| w[i] * v[i]).sum::<f64>();
        let powers = |k: i32| -> Vec<f64> { c.iter().map(|x| x.powi(k)).collect() };
        let ac = times_a(&c);
        close(weighted(&b, &ac), 1.0 / 6.0, "Σ b·A·c");
        close(weighted(&b, &times_a(&ac)), 1.0 / 24.0, "Σ b·A·A·c");
        close(weighted(&b, &times_a(&times_a(&ac))), 1.0 / 120.0, "Σ b·A·A·A·c");
        close(weighted(&b, &times_a(&times_a(&times_a(&ac)))), 1.0 / 720.0, "Σ b·A⁴·c");
        close(weighted(&b, &times_a(&powers(4))), 1.0 / 30.0, "Σ b·A·c⁴");
        let c_ac: Vec<f64> = (0..STAGES).map(|i| c[i] * ac[i]).collect();
        close(weighted(&b, &times_a(&c_ac)), 1.0 / 40.0, "Σ b·A·(c·A·c)");
        close(weighted(&b, &c_ac), 1.0 / 8.0, "Σ b·c·A·c");
        let c2_ac: Vec<f64> = (0..STAGES).map(|i| c[i] * c[i] * ac[i]).collect();
        close(weighted(&b, &c2_ac), 1.0 / 10.0, "Σ b·c²·A·c");
    }

    /// The stage flagged as the candidate is the one whose state the accepted step returns.
    #[test]
    fn flags_the_stage_that_is_the_solution() {
        let mut y = [1.0, 0.0];
        let mut candidates = Vec::new();
        integrate::<2, ()>(
            |_, y, candidate, dy| {
                if candidate {
                    candidates.push(*y);
                }
                *dy = [y[1], -y[0]];
                Ok(())
            },
            (0.0, 1.0),
            &mut y,
            &mut 0.25,
            relative(1e-9),
        )
        .unwrap();
        assert!(candidates.len() >= 4, "{candidates:?}");
        assert_eq!(candidates.last(), Some(&y));
    }

    #[test]
    fn lands_on_the_end_and_reports_failures() {
        let mut y = [0.0, 1.0];
        let mut h = 0.3;
        let drift = |_, y: &[f64; 2], _, dy: &mut [f64; 2]| {
            *dy = [y[1], 0.0];
            Ok(())
        };
        integrate::<2, ()>(drift, (0.0, 1.0), &mut y, &mut h, relative(1e-8)).unwrap();
        assert!((y[0] - 1.0).abs() < 1e-15, "{y:?}");
        let failing = integrate::<2, &str>(
            |t, y, _, dy| {
                *dy = [y[1], 0.0];
                if t > 0.5 {
                    Err("beyond")
                } else {
                    Ok(())
                }
            },
            (0.0, 1.0),
            &mut [0.0, 1.0],
            &mut 0.1,
            relative(1e-8),
        );
        assert!(matches!(failing, Err(Stop::Derivative { error: "beyond", .. })));
        // Non-finite derivatives past t = 0.5: the step shrinks to nothing there.
        let blowing_up = integrate::<2, ()>(
            |t, y, _, dy| {
                *dy = [if t > 0.5 { f64::NAN } else { y[1] }, 0.0];
                Ok(())
            },
            (0.0, 1.0),
            &mut [1.0, 0.0],
            &mut 0.1,
            relative(1e-8),
        );
        assert!(matches!(blowing_up, Err(Stop::StepSize { .. })), "{blowing_up:?}");
        // A span more steps long than the budget: it ends there.
        let oscillator = |_, y: &[f64; 2], _, dy: &mut [f64; 2]| {
            *dy = [y[1], -y[0]];
            Ok(())
        };
        let endless = integrate::<2, ()>(oscillator, (0.0, 1e7), &mut [1.0, 0.0], &mut 1.0, relative(1e-8));
        assert!(matches!(endless, Err(Stop::Budget { t }) if t > 0.0 && t < 1e7), "{endless:?}");
    }
}
