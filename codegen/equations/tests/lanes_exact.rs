//! Chains computed two at a time give the same numbers as one at a time, bit for bit: each rig
//! emitted without pairing, on states inside and outside the workspace. The built rig's chains
//! pair with every number folded in, the skew rig's through lane constants.

use psu6_model::sample::{random_motion, SplitMix64};
use psu6_model::Rig;

mod common;

use common::{bits, Evaluate};

psu6_equations::generated_module!(one_lane, "rig_one_lane.rs");
psu6_equations::generated_module!(skew_one_lane, "skew_rig_one_lane.rs");

/// What a test compares of one evaluation: the bits of every output, or the error's text.
type Outcome = Result<Vec<u64>, String>;

fn outcome(
    evaluate: Evaluate,
    platform: &[f64; 10],
    q: &[f64; 6],
    q_dot: &[f64; 6],
    q_ddot: &[f64; 6],
    load: &[f64; 6],
) -> Outcome {
    evaluate(q, q_dot, q_ddot, load, platform)
        .map(|r| {
            let mut all = [r.s, r.s_dot, r.s_ddot, r.forces].concat();
            all.extend(r.jacobian.as_flattened());
            bits(&all)
        })
        .map_err(|e| e.to_string())
}

/// `paired` and `one_lane` agree on 10,000 states of `rig`, every tenth well outside the workspace.
fn compare(rig: &Rig, paired: Evaluate, one_lane: Evaluate) {
    let platform = rig.platform.values();
    let run = |q: &[f64; 6], q_dot: &[f64; 6], q_ddot: &[f64; 6], load: &[f64; 6]| {
        (outcome(paired, &platform, q, q_dot, q_ddot, load), outcome(one_lane, &platform, q, q_dot, q_ddot, load))
    };
    let mut rng = SplitMix64::new(7);
    let (mut compared, mut failed) = (0, 0);
    for k in 0..10_000 {
        let motion = random_motion(rig, &mut rng);
        let (mut q, q_dot, q_ddot): ([f64; 6], [f64; 6], [f64; 6]) =
            (motion.q.into(), motion.qd.into(), motion.qdd.into());
        if k % 10 == 0 {
            q[2] += 0.5 * (1.0 + rng.symmetric());
        }
        let load: [f64; 6] = rng.vector6([300.0, 300.0, 300.0, 60.0, 60.0, 60.0]).into();
        let (paired, single) = run(&q, &q_dot, &q_ddot, &load);
        match &paired {
            Ok(_) => compared += 1,
            Err(_) => failed += 1,
        }
        assert_eq!(paired, single, "state {k}");
    }
    assert!(compared > 8_000 && failed > 100, "{compared} valid, {failed} unreachable states");
}

#[test]
fn the_built_rig_paired_and_one_lane_agree_bit_for_bit() {
    let built = common::built();
    compare(&built.rig, built.evaluate, one_lane::evaluate);
    let q = [0.01, -0.02, 0.03, 0.04, -0.05, 0.06];
    let positions = |s: [f64; 6]| bits(&s);
    assert_eq!(
        psu6_equations::slider_positions(&q).map(positions).ok(),
        one_lane::slider_positions(&q).map(positions).ok()
    );
}

#[test]
fn the_skew_rig_paired_and_one_lane_agree_bit_for_bit() {
    let skew = common::skew();
    compare(&skew.rig, skew.evaluate, skew_one_lane::evaluate);
}

type EvaluateDerivatives = fn(
    &[f64; 6],
    &[f64; 6],
    &[f64; 6],
    &[f64; 6],
    &[f64; 10],
    &mut psu6_equations::Derivatives,
) -> Result<(), psu6_equations::PoseError>;

/// The derivatives, paired (their own pairs besides `evaluate`'s) and one lane at a time, agree
/// bit for bit on 2,000 states of `rig`.
fn compare_derivatives(rig: &Rig, paired: EvaluateDerivatives, one_lane: EvaluateDerivatives) {
    let platform = rig.platform.values();
    let outcome =
        |derivatives: EvaluateDerivatives, q: &[f64; 6], q_dot: &[f64; 6], q_ddot: &[f64; 6], load: &[f64; 6]| {
            let mut d = psu6_equations::Derivatives::ZERO;
            derivatives(q, q_dot, q_ddot, load, &platform, &mut d)
                .map(|()| {
                    let mut all = d.motion.as_flattened().to_vec();
                    let solution = &d.solution;
                    all.extend(solution.s.iter().chain(&solution.s_dot).chain(&solution.s_ddot));
                    all.extend(solution.jacobian.as_flattened());
                    all.push(solution.determinant);
                    all.extend(d.jacobian_derivatives.as_flattened().as_flattened());
                    all.extend(d.generalized_force_derivatives.as_flattened());
                    all.extend(solution.forces);
                    all.extend(d.force_derivatives.as_flattened());
                    bits(&all)
                })
                .map_err(|e| e.to_string())
        };
    let mut rng = SplitMix64::new(8);
    let mut compared = 0;
    for k in 0..2_000 {
        let motion = random_motion(rig, &mut rng);
        let (q, q_dot, q_ddot): ([f64; 6], [f64; 6], [f64; 6]) = (motion.q.into(), motion.qd.into(), motion.qdd.into());
        let load: [f64; 6] = rng.vector6([300.0, 300.0, 300.0, 60.0, 60.0, 60.0]).into();
        let (a, b) = (outcome(paired, &q, &q_dot, &q_ddot, &load), outcome(one_lane, &q, &q_dot, &q_ddot, &load));
        compared += usize::from(a.is_ok());
        assert_eq!(a, b, "state {k}");
    }
    assert!(compared > 1_900, "{compared} valid states");
}

#[test]
fn the_derivatives_paired_and_one_lane_agree_bit_for_bit() {
    compare_derivatives(&common::built().rig, psu6_equations::evaluate_derivatives, one_lane::evaluate_derivatives);
    compare_derivatives(
        &common::skew().rig,
        common::skew_rig::evaluate_derivatives,
        skew_one_lane::evaluate_derivatives,
    );
}

/// The elastic equations of `rig`, paired and one lane, on 10,000 deflected states.
fn compare_elastic(rig: &Rig, paired: common::ElasticEvaluate, one_lane: common::ElasticEvaluate) {
    let base = psu6_model::elastic::Spring::of(rig).unwrap();
    let spring = [base.stiffness, base.damping];
    let platform = rig.platform.values();
    let mut rng = SplitMix64::new(8);
    let mut compared = 0;
    for k in 0..10_000 {
        let motion = random_motion(rig, &mut rng);
        let Ok(command) = rig.slider_command(&motion) else { continue };
        let sliders = psu6_equations::SliderMotion {
            s: command.s.into(),
            s_dot: command.s_dot.into(),
            s_ddot: command.s_ddot.into(),
        };
        let q: [f64; 6] = (motion.q + 1e-4 * rng.vector6([1.0; 6])).into();
        let q_dot: [f64; 6] = (motion.qd + 1e-2 * rng.vector6([1.0; 6])).into();
        let load: [f64; 6] = rng.vector6([300.0, 300.0, 300.0, 60.0, 60.0, 60.0]).into();
        let run = |evaluate: common::ElasticEvaluate| {
            evaluate(&q, &q_dot, &sliders, &load, &platform, &spring)
                .map(|r| bits(&[r.q_ddot, r.forces, r.tensions].concat()))
                .map_err(|e| e.to_string())
        };
        let (a, b) = (run(paired), run(one_lane));
        compared += usize::from(a.is_ok());
        assert_eq!(a, b, "state {k}");
    }
    assert!(compared > 9_000, "{compared} valid states");
}

#[test]
fn the_elastic_equations_paired_and_one_lane_agree_bit_for_bit() {
    let (built, skew) = (common::built(), common::skew());
    compare_elastic(&built.rig, built.elastic, one_lane::elastic_evaluate);
    compare_elastic(&skew.rig, skew.elastic, skew_one_lane::elastic_evaluate);
}

/// The hot functions' two builds (see `generate`: the x86-64 baseline and AVX, chosen at run
/// time) give the same bits: each rig's `evaluate`, `evaluate_derivatives` and
/// `elastic_evaluate` on 10,000 states as above, and `slider_motion` and
/// `elastic_acceleration` on the built rig's.
#[test]
fn the_avx_and_baseline_builds_agree_bit_for_bit() {
    use common::skew_rig;
    use psu6_equations as built_rig;
    if !psu6_equations::kernel::avx() {
        eprintln!("this CPU has no AVX: the generated functions run their baseline build only");
        return;
    }
    let (built, skew) = (common::built(), common::skew());
    compare(&built.rig, built_rig::evaluate, built_rig::evaluate_baseline);
    compare(&skew.rig, skew_rig::evaluate, skew_rig::evaluate_baseline);
    compare_derivatives(&built.rig, built_rig::evaluate_derivatives, built_rig::evaluate_derivatives_baseline);
    compare_derivatives(&skew.rig, skew_rig::evaluate_derivatives, skew_rig::evaluate_derivatives_baseline);
    compare_elastic(&built.rig, built_rig::elastic_evaluate, built_rig::elastic_evaluate_baseline);
    compare_elastic(&skew.rig, skew_rig::elastic_evaluate, skew_rig::elastic_evaluate_baseline);

    let spring = psu6_model::elastic::Spring::of(&built.rig).map(|s| [s.stiffness, s.damping]).unwrap();
    let platform = built.rig.platform.values();
    let mut rng = SplitMix64::new(9);
    let mut compared = 0;
    for k in 0..10_000 {
        let motion = random_motion(&built.rig, &mut rng);
        let (q, q_dot, q_ddot): ([f64; 6], [f64; 6], [f64; 6]) = (motion.q.into(), motion.qd.into(), motion.qdd.into());
        let motion_bits = |f: common::SliderMotionOf| {
            f(&q, &q_dot, &q_ddot).map(|m| bits(&[m.s, m.s_dot, m.s_ddot].concat())).map_err(|e| e.to_string())
        };
        assert_eq!(motion_bits(built_rig::slider_motion), motion_bits(built_rig::slider_motion_baseline), "state {k}");
        let Ok(sliders) = built_rig::slider_motion(&q, &q_dot, &q_ddot) else { continue };
        let deflected: [f64; 6] = std::array::from_fn(|i| q[i] + 1e-4 * rng.symmetric());
        let load: [f64; 6] = rng.vector6([300.0, 300.0, 300.0, 60.0, 60.0, 60.0]).into();
        let acceleration = |f: common::ElasticAcceleration| {
            f(&deflected, &q_dot, &sliders, &load, &platform, &spring).map(|a| bits(&a)).map_err(|e| e.to_string())
        };
        let avx = acceleration(built_rig::elastic_acceleration);
        compared += usize::from(avx.is_ok());
        assert_eq!(avx, acceleration(built_rig::elastic_acceleration_baseline), "state {k}");
        // Without the inputs' check: the same numbers for finite inputs.
        assert_eq!(avx, acceleration(built_rig::elastic_acceleration_unchecked), "state {k}");
        assert_eq!(motion_bits(built_rig::slider_motion), motion_bits(built_rig::slider_motion_unchecked), "state {k}");
    }
    assert!(compared > 9_000, "{compared} valid states");
}

/// The functions without the inputs' check return, not panic, on a non-finite input: NaN
/// results or an error of the computation (the checked functions name the input instead).
#[test]
fn the_unchecked_functions_return_on_non_finite_inputs() {
    let built = common::built();
    let spring = psu6_model::elastic::Spring::of(&built.rig).map(|s| [s.stiffness, s.damping]).unwrap();
    let platform = built.rig.platform.values();
    let motion = psu6_model::Motion::default();
    let (q, q_dot, q_ddot): ([f64; 6], [f64; 6], [f64; 6]) = (motion.q.into(), motion.qd.into(), motion.qdd.into());
    let sliders = psu6_equations::slider_motion(&q, &q_dot, &q_ddot).unwrap();
    for bad in [f64::NAN, f64::INFINITY] {
        let mut state = q;
        state[4] = bad;
        let unchecked =
            psu6_equations::elastic_acceleration_unchecked(&state, &q_dot, &sliders, &[0.0; 6], &platform, &spring);
        assert!(unchecked.map_or(true, |a| a.iter().any(|v| !v.is_finite())), "{unchecked:?}");
        let checked = psu6_equations::elastic_acceleration(&state, &q_dot, &sliders, &[0.0; 6], &platform, &spring);
        assert_eq!(checked, Err(psu6_equations::PoseError::NonFinite { variable: "actual_pitch" }));
        let motion = psu6_equations::slider_motion_unchecked(&state, &q_dot, &q_ddot);
        assert!(motion.map_or(true, |m| m.s.iter().any(|v| !v.is_finite())), "{motion:?}");
    }
}
