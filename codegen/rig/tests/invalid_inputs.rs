//! The generated code's answers to inputs it cannot use: every non-finite input is named as the
//! FMU names it, the first one when there are several, and a finite input is never reported.

use psu6_rig::{evaluate, slider_positions, PlatformParams, PoseError};

/// The inputs of `evaluate` in argument order, as the FMU names them.
const NAMES: [&str; 34] = [
    "x",
    "y",
    "z",
    "roll",
    "pitch",
    "yaw", //
    "x_dot",
    "y_dot",
    "z_dot",
    "roll_dot",
    "pitch_dot",
    "yaw_dot", //
    "x_ddot",
    "y_ddot",
    "z_ddot",
    "roll_ddot",
    "pitch_ddot",
    "yaw_ddot", //
    "load_Fx",
    "load_Fy",
    "load_Fz",
    "load_Mx",
    "load_My",
    "load_Mz", //
    "platform_mass",
    "platform_com_x",
    "platform_com_y",
    "platform_com_z", //
    "platform_Ixx",
    "platform_Iyy",
    "platform_Izz",
    "platform_Ixy",
    "platform_Ixz",
    "platform_Iyz",
];

/// A reachable state with every input non-zero, as one flat vector.
fn state() -> [f64; 34] {
    let p = PlatformParams::DEFAULT;
    let mut v = [0.0; 34];
    for (k, x) in v[..24].iter_mut().enumerate() {
        *x = 0.01 * (k as f64 + 1.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
    }
    v[24..].copy_from_slice(&[p.mass, p.com_x, p.com_y, p.com_z, p.ixx, p.iyy, p.izz, p.ixy, p.ixz, p.iyz]);
    v
}

fn run(v: &[f64; 34]) -> Result<psu6_rig::Solution, PoseError> {
    let part = |k: usize| -> [f64; 6] { v[6 * k..6 * k + 6].try_into().unwrap() };
    let p = PlatformParams {
        mass: v[24],
        com_x: v[25],
        com_y: v[26],
        com_z: v[27],
        ixx: v[28],
        iyy: v[29],
        izz: v[30],
        ixy: v[31],
        ixz: v[32],
        iyz: v[33],
    };
    evaluate(&part(0), &part(1), &part(2), &part(3), &p)
}

#[test]
fn the_state_is_valid() {
    let solution = run(&state()).expect("the test state is reachable");
    assert!(solution.forces.iter().all(|f| f.is_finite() && *f != 0.0));
}

#[test]
fn each_non_finite_input_is_named() {
    for (k, name) in NAMES.iter().enumerate() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = state();
            v[k] = bad;
            assert_eq!(run(&v).unwrap_err(), PoseError::NonFinite { variable: name }, "input {k} = {bad}");
        }
    }
}

#[test]
fn the_first_non_finite_input_is_named() {
    let mut v = state();
    v[33] = f64::NAN;
    v[7] = f64::INFINITY;
    v[20] = f64::NEG_INFINITY;
    assert_eq!(run(&v).unwrap_err(), PoseError::NonFinite { variable: "y_dot" });
}

#[test]
fn a_positive_and_a_negative_infinity_are_caught_together() {
    // Their sum is NaN, not ±∞: the probe must still trip.
    let mut v = state();
    v[18] = f64::INFINITY;
    v[19] = f64::NEG_INFINITY;
    assert_eq!(run(&v).unwrap_err(), PoseError::NonFinite { variable: "load_Fx" });
}

#[test]
fn finite_inputs_whose_sum_overflows_are_not_reported() {
    // 2·1e308 overflows the probe's sum; the inputs are finite, so the code must go on.
    let mut v = state();
    v[18] = 1e308;
    v[21] = 1e308;
    let result = run(&v);
    assert!(!matches!(result, Err(PoseError::NonFinite { .. })), "{result:?}");
    let mut reference = state();
    reference[18] = 0.0;
    reference[21] = 0.0;
    let (s, expected) = (result.unwrap().s, run(&reference).unwrap().s);
    assert_eq!(s, expected, "the load does not move the sliders");
}

#[test]
fn positions_name_a_non_finite_pose() {
    let mut q = [0.0; 6];
    q[4] = f64::NAN;
    assert_eq!(slider_positions(&q).unwrap_err(), PoseError::NonFinite { variable: "pitch" });
}
