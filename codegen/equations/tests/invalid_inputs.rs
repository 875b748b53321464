//! The generated code's answers to inputs it cannot use: every non-finite input is named as the
//! FMU names it, the first one when there are several, and a finite input is never reported.

use psu6_equations::{evaluate, slider_positions, PoseError, PLATFORM_DEFAULT};
use psu6_model::signals::{rigid, rigid::TABLE, Key};

/// The inputs of `evaluate` in argument order.
const GROUPS: [Key; 5] = [Key::Pose, Key::PoseRate, Key::PoseAcceleration, Key::Load, Key::Platform];

/// Their signal indices.
fn inputs() -> Vec<usize> {
    GROUPS.iter().flat_map(|&key| TABLE.range(key)).collect()
}

/// A reachable state with every input non-zero, indexed by signal.
fn state() -> [f64; rigid::SIGNALS] {
    let mut v = [0.0; rigid::SIGNALS];
    for (k, i) in inputs().into_iter().take(24).enumerate() {
        v[i] = 0.01 * (k as f64 + 1.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
    }
    TABLE.write(&mut v, Key::Platform, &PLATFORM_DEFAULT);
    v
}

fn run(v: &[f64; rigid::SIGNALS]) -> Result<psu6_equations::Solution, PoseError> {
    let [q, q_dot, q_ddot, load] =
        [Key::Pose, Key::PoseRate, Key::PoseAcceleration, Key::Load].map(|k| TABLE.read(v, k));
    evaluate(&q, &q_dot, &q_ddot, &load, &TABLE.read(v, Key::Platform))
}

/// Signal `index` of a state.
fn named(index: usize) -> String {
    TABLE.name(index).unwrap()
}

#[test]
fn the_state_is_valid() {
    let solution = run(&state()).expect("the test state is reachable");
    assert!(solution.forces.iter().all(|f| f.is_finite() && *f != 0.0));
}

#[test]
fn each_non_finite_input_is_named() {
    let inputs = inputs();
    assert_eq!(inputs.len(), 34);
    for i in inputs {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = state();
            v[i] = bad;
            let variable = match run(&v) {
                Err(PoseError::NonFinite { variable }) => variable,
                other => panic!("{} = {bad}: {other:?}", named(i)),
            };
            assert_eq!(variable, named(i));
        }
    }
}

#[test]
fn the_first_non_finite_input_is_named() {
    let mut v = state();
    for (name, bad) in [("platform_Iyz", f64::NAN), ("y_dot", f64::INFINITY), ("load_Fz", f64::NEG_INFINITY)] {
        v[TABLE.find(name).unwrap()] = bad;
    }
    assert_eq!(run(&v).unwrap_err(), PoseError::NonFinite { variable: "y_dot" });
}

#[test]
fn a_positive_and_a_negative_infinity_are_caught_together() {
    // Their sum is NaN, not ±∞: the probe must still trip.
    let mut v = state();
    v[TABLE.find("load_Fx").unwrap()] = f64::INFINITY;
    v[TABLE.find("load_Fy").unwrap()] = f64::NEG_INFINITY;
    assert_eq!(run(&v).unwrap_err(), PoseError::NonFinite { variable: "load_Fx" });
}

#[test]
fn finite_inputs_whose_sum_overflows_are_not_reported() {
    // 2·1e308 overflows the probe's sum; the inputs are finite, so the code must go on.
    let (fx, mx) = (TABLE.find("load_Fx").unwrap(), TABLE.find("load_Mx").unwrap());
    let mut v = state();
    v[fx] = 1e308;
    v[mx] = 1e308;
    let result = run(&v);
    assert!(!matches!(result, Err(PoseError::NonFinite { .. })), "{result:?}");
    let mut reference = state();
    reference[fx] = 0.0;
    reference[mx] = 0.0;
    let (s, expected) = (result.unwrap().s, run(&reference).unwrap().s);
    assert_eq!(s, expected, "the load does not move the sliders");
}

#[test]
fn positions_name_a_non_finite_pose() {
    let mut q = [0.0; 6];
    q[4] = f64::NAN;
    assert_eq!(slider_positions(&q).unwrap_err(), PoseError::NonFinite { variable: "pitch" });
}
