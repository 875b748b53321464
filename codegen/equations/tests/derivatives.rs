//! The generated derivatives with respect to the 24 inputs against central differences of the
//! generated `evaluate`, on random states of the built rig and the skew rig.

use psu6_equations::{Derivatives, PoseError, Solution};
use psu6_model::sample::{random_load, random_motion, SplitMix64};

mod common;

type EvaluateDerivatives =
    fn(&[f64; 6], &[f64; 6], &[f64; 6], &[f64; 6], &[f64; 10], &mut Derivatives) -> Result<(), PoseError>;

/// The 25 outputs but the condition number, as one vector: s, ṡ, s̈, F.
fn outputs(solution: &Solution) -> Vec<f64> {
    [solution.s, solution.s_dot, solution.s_ddot, solution.forces].concat()
}

/// Worst |generated − central difference| over the states, relative to each output's scale
/// (its largest derivative over the inputs, times the input's step).
fn worst_difference(generated: &common::Generated, derivatives: EvaluateDerivatives, states: usize) -> f64 {
    let mut rng = SplitMix64::new(17);
    let platform = generated.rig.platform.values();
    let mut worst = 0.0f64;
    for _ in 0..states {
        let motion = random_motion(&generated.rig, &mut rng);
        let load = random_load(&mut rng, 500.0, 100.0);
        let mut inputs = psu6_model::signals::rigid::inputs(&motion, &load);
        let split =
            |u: &[f64; 24]| -> [[f64; 6]; 4] { std::array::from_fn(|k| u[6 * k..6 * k + 6].try_into().unwrap()) };
        let [q, q_dot, q_ddot, l] = split(&inputs);
        let mut d = Derivatives::ZERO;
        derivatives(&q, &q_dot, &q_ddot, &l, &platform, &mut d).unwrap();
        // Generated ∂output/∂input, outputs as in `outputs`.
        let analytic = |o: usize, u: usize| if o < 18 { d.motion[u][o] } else { d.force_derivatives[o - 18][u] };
        let mut scale = [0.0f64; 24];
        for (o, s) in scale.iter_mut().enumerate() {
            *s = (0..24).map(|u| analytic(o, u).abs()).fold(0.0, f64::max);
        }
        for u in 0..24 {
            let h = 3e-6 * inputs[u].abs().max(if u >= 18 { 100.0 } else { 1.0 });
            let mut at = |delta: f64| {
                let saved = inputs[u];
                inputs[u] += delta;
                let [q, q_dot, q_ddot, l] = split(&inputs);
                inputs[u] = saved;
                outputs(&(generated.evaluate)(&q, &q_dot, &q_ddot, &l, &platform).unwrap())
            };
            // Richardson's extrapolation of two central differences: error O(h⁴), which near
            // the skew rig's singular poses (forces' curvature large) still resolves 1e-6.
            let (plus, minus, plus_half, minus_half) = (at(h), at(-h), at(h / 2.0), at(-h / 2.0));
            for o in 0..24 {
                let (wide, narrow) = ((plus[o] - minus[o]) / (2.0 * h), (plus_half[o] - minus_half[o]) / h);
                let central = (4.0 * narrow - wide) / 3.0;
                worst = worst.max((analytic(o, u) - central).abs() / scale[o].max(1e-300));
            }
        }
        // The results the derivatives come with are evaluate's, to the bit.
        assert_eq!(d.solution, (generated.evaluate)(&q, &q_dot, &q_ddot, &l, &platform).unwrap());
    }
    worst
}

#[test]
fn the_derivatives_are_the_central_differences_of_evaluate_on_both_rigs() {
    for (name, generated, derivatives) in [
        ("built", common::built(), psu6_equations::evaluate_derivatives as EvaluateDerivatives),
        ("skew", common::skew(), common::skew_rig::evaluate_derivatives),
    ] {
        let worst = worst_difference(&generated, derivatives, 200);
        eprintln!("{name}: worst |∂ − central difference| {worst:.2e} of each output's largest derivative");
        assert!(worst < 1e-6, "{name}: {worst:e}");
    }
}
