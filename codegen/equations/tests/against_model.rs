//! The generated Lagrange code against the numeric Newton–Euler / virtual-work path of
//! psu6-model, on random states inside the workspace, for the built rig and a skewed one.

use nalgebra::{Vector3, Vector6};
use psu6_equations::PoseError;
use psu6_model::sample::{random_load, random_motion, random_platform, SplitMix64};
use psu6_model::{KinematicsError, Motion, Wrench};

mod common;

use common::Generated;

/// Worst |generated − reference| over N states, each scaled by max |reference|.
#[derive(Default, Debug)]
struct Worst {
    s: f64,
    s_dot: f64,
    s_ddot: f64,
    jacobian: f64,
    forces: f64,
}

fn compare(generated: &Generated, samples: usize, seed: u64) -> Worst {
    let rig = &generated.rig;
    let mut rng = SplitMix64::new(seed);
    let mut worst = Worst::default();
    let mut scale = Worst::default();
    let update = |worst: &mut f64, scale: &mut f64, got: &[f64], want: &[f64]| {
        for (g, w) in got.iter().zip(want) {
            *worst = worst.max((g - w).abs());
            *scale = scale.max(w.abs());
        }
    };
    for _ in 0..samples {
        let motion = random_motion(rig, &mut rng);
        let platform = random_platform(&rig.platform, &mut rng);
        let load = random_load(&mut rng, 500.0, 100.0);
        let kin = rig.kinematics(&motion).unwrap();
        let forces = rig.inverse_dynamics(&platform, &kin, &load).unwrap();
        let got = generated.solve(&motion, &load, &platform).unwrap();
        update(&mut worst.s, &mut scale.s, &got.s, kin.slider_positions().as_slice());
        update(&mut worst.s_dot, &mut scale.s_dot, &got.s_dot, kin.slider_velocities().as_slice());
        update(&mut worst.s_ddot, &mut scale.s_ddot, &got.s_ddot, kin.slider_accelerations().as_slice());
        let reference_jacobian: Vec<f64> =
            (0..6).flat_map(|i| (0..6).map(move |j| (i, j))).map(|(i, j)| kin.jacobian[(i, j)]).collect();
        update(&mut worst.jacobian, &mut scale.jacobian, got.jacobian.as_flattened(), &reference_jacobian);
        update(&mut worst.forces, &mut scale.forces, &got.forces, forces.as_slice());
    }
    Worst {
        s: worst.s / scale.s,
        s_dot: worst.s_dot / scale.s_dot,
        s_ddot: worst.s_ddot / scale.s_ddot,
        jacobian: worst.jacobian / scale.jacobian,
        forces: worst.forces / scale.forces,
    }
}

fn assert_within(worst: &Worst, tolerance: f64) {
    eprintln!("{worst:?}");
    for (name, value) in
        [("s", worst.s), ("s_dot", worst.s_dot), ("s_ddot", worst.s_ddot), ("J", worst.jacobian), ("F", worst.forces)]
    {
        assert!(value <= tolerance, "{name}: max |generated − reference| = {value:e} · max |reference| ({worst:?})");
    }
}

#[test]
fn built_rig_matches_the_numeric_reference_on_10000_states() {
    let worst = compare(&common::built(), 10_000, 1);
    assert_within(&worst, 1e-9);
}

#[test]
fn skewed_rig_matches_the_numeric_reference_on_10000_states() {
    let skew = common::skew();
    assert!(skew.rig.chains.iter().any(|c| (c.rail_direction - Vector3::x()).norm() > 0.1));
    let worst = compare(&skew, 10_000, 2);
    assert_within(&worst, 1e-9);
}

#[test]
fn default_parameters_are_the_geometry_files() {
    assert_eq!(common::built().rig.platform.values(), psu6_equations::PLATFORM_DEFAULT);
    assert_eq!(common::skew().rig.platform.values(), common::skew_rig::PLATFORM_DEFAULT);
}

#[test]
fn static_home_forces_of_the_built_rig() {
    let built = common::built();
    let rig = &built.rig;
    let motion = Motion::default();
    let got = built.solve(&motion, &Wrench::default(), &rig.platform).unwrap();
    let want = rig.slider_forces(&rig.platform, &motion, &Wrench::default()).unwrap();
    for i in 0..6 {
        assert!((got.forces[i] - want[i]).abs() <= 1e-10 * want.amax(), "F{}: {} vs {}", i + 1, got.forces[i], want[i]);
    }
}

#[test]
fn unreachable_poses_name_the_chain_like_the_model() {
    let built = common::built();
    let rig = &built.rig;
    let mut rng = SplitMix64::new(9);
    let mut unreachable = 0;
    for _ in 0..2000 {
        let q: [f64; 6] = rng.vector6([0.8, 0.8, 0.8, 0.8, 0.8, 0.8]).into();
        let reference = rig.slider_positions(&Vector6::from(q));
        let generated = (built.positions)(&q).map_err(|e| e.to_string());
        match reference {
            Ok(s) => {
                let got = generated.expect("reachable for the model, so for the generated code");
                assert!((Vector6::from(got) - s).amax() < 1e-12);
            }
            Err(KinematicsError::Unreachable { chain, .. }) => {
                unreachable += 1;
                let message = generated.expect_err("unreachable for the model");
                assert!(message.starts_with(&format!("chain {chain}: unreachable")), "{message}");
            }
            Err(other) => panic!("unexpected {other}"),
        }
    }
    assert!(unreachable > 100, "the sample reaches outside the workspace ({unreachable})");
}

#[test]
fn non_finite_inputs_are_named() {
    let built = common::built();
    let platform = &built.rig.platform;
    let mut motion = Motion::default();
    motion.qd[4] = f64::NAN;
    let error = built.solve(&motion, &Wrench::default(), platform).unwrap_err();
    assert_eq!(error, PoseError::NonFinite { variable: "pitch_dot" });
    let mut odd = platform.clone();
    odd.inertia[(0, 2)] = f64::INFINITY;
    let error = built.solve(&Motion::default(), &Wrench::default(), &odd).unwrap_err();
    assert_eq!(error, PoseError::NonFinite { variable: "platform_Ixz" });
}

#[test]
fn huge_finite_inputs_are_not_reported_as_non_finite() {
    // The one-compare finiteness probe must not mistake large values for infinities.
    let built = common::built();
    let mut motion = Motion::default();
    motion.qd[0] = 1e300;
    let load = Wrench::from_values(&[1e300, 0.0, 0.0, 0.0, 0.0, -1e300]);
    let error = built.solve(&motion, &load, &built.rig.platform).err();
    assert!(!matches!(error, Some(PoseError::NonFinite { .. })), "{error:?}");
}
