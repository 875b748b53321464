//! The generated Lagrange code against the numeric Newton–Euler / virtual-work path of
//! psu6-model, on random states inside the workspace, for the built rig and a skewed one.

use nalgebra::{Matrix3, Vector3, Vector6};
use psu6_model::sample::{random_motion, SplitMix64};
use psu6_model::{KinematicsError, Motion, PlatformInertia, Rig, Wrench};

#[macro_use]
mod common;

psu6_rig::generated_module!(skew_rig, "skew_rig.rs");

/// One generated rig module, as the test sees it.
trait Generated {
    type Params;
    fn params(p: &PlatformInertia) -> Self::Params;
    fn evaluate(m: &Motion, load: &[f64; 6], p: &Self::Params) -> Result<Outputs, String>;
    fn positions(q: &[f64; 6]) -> Result<[f64; 6], String>;
}

#[derive(Debug)]
struct Outputs {
    s: [f64; 6],
    s_dot: [f64; 6],
    s_ddot: [f64; 6],
    jacobian: [[f64; 6]; 6],
    forces: [f64; 6],
}

macro_rules! generated {
    ($name:ident, $module:ident) => {
        struct $name;
        impl Generated for $name {
            type Params = $module::PlatformParams;
            fn params(p: &PlatformInertia) -> Self::Params {
                platform_params!($module, p)
            }
            fn evaluate(m: &Motion, load: &[f64; 6], p: &Self::Params) -> Result<Outputs, String> {
                use $module as g;
                let r = g::evaluate(&m.q.into(), &m.qd.into(), &m.qdd.into(), load, p).map_err(|e| e.to_string())?;
                Ok(Outputs { s: r.s, s_dot: r.s_dot, s_ddot: r.s_ddot, jacobian: r.jacobian, forces: r.forces })
            }
            fn positions(q: &[f64; 6]) -> Result<[f64; 6], String> {
                use $module as g;
                g::slider_positions(q).map_err(|e| e.to_string())
            }
        }
    };
}

mod built {
    pub use psu6_rig::*;
}
generated!(BuiltRig, built);
generated!(SkewRig, skew_rig);

/// A physical platform near the file's: mass ±50 %, CoM ±5 cm, inertia rotated and rescaled.
fn random_platform(base: &PlatformInertia, rng: &mut SplitMix64) -> PlatformInertia {
    loop {
        let axis = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
        let rotation = nalgebra::Rotation3::new(axis).into_inner();
        let principal = Matrix3::from_diagonal(&Vector3::new(
            0.3 + 2.0 * (1.0 + rng.symmetric()),
            0.3 + 2.0 * (1.0 + rng.symmetric()),
            0.3 + 2.0 * (1.0 + rng.symmetric()),
        ));
        let candidate = PlatformInertia {
            mass: base.mass * (1.0 + 0.5 * rng.symmetric()),
            com: base.com + 0.05 * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
            inertia: rotation * principal * rotation.transpose(),
        };
        if candidate.validate().is_ok() {
            return candidate;
        }
    }
}

/// Worst |generated − reference| over N states, each scaled by max |reference|.
#[derive(Default, Debug)]
struct Worst {
    s: f64,
    s_dot: f64,
    s_ddot: f64,
    jacobian: f64,
    forces: f64,
}

fn compare<G: Generated>(rig: &Rig, samples: usize, seed: u64) -> Worst {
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
        let load = Wrench {
            force: 500.0 * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
            moment: 100.0 * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
        };
        let kin = rig.kinematics(&motion).unwrap();
        let forces = rig.inverse_dynamics(&platform, &kin, &load).unwrap();
        let load_array: [f64; 6] =
            [load.force.x, load.force.y, load.force.z, load.moment.x, load.moment.y, load.moment.z];
        let got = G::evaluate(&motion, &load_array, &G::params(&platform)).unwrap();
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

fn built_rig() -> Rig {
    Rig::from_file(psu6_rig::GEOMETRY_SOURCE).unwrap()
}

#[test]
fn built_rig_matches_the_numeric_reference_on_10000_states() {
    let worst = compare::<BuiltRig>(&built_rig(), 10_000, 1);
    assert_within(&worst, 1e-9);
}

#[test]
fn skewed_rig_matches_the_numeric_reference_on_10000_states() {
    let rig = Rig::from_file(skew_rig::GEOMETRY_SOURCE).unwrap();
    assert!(rig.chains.iter().any(|c| (c.rail_direction - Vector3::x()).norm() > 0.1));
    let worst = compare::<SkewRig>(&rig, 10_000, 2);
    assert_within(&worst, 1e-9);
}

#[test]
fn default_parameters_are_the_geometry_files() {
    let rig = built_rig();
    assert_eq!(BuiltRig::params(&rig.platform), psu6_rig::PlatformParams::DEFAULT);
}

#[test]
fn static_home_forces_of_the_built_rig() {
    let rig = built_rig();
    let motion = Motion::default();
    let got = BuiltRig::evaluate(&motion, &[0.0; 6], &psu6_rig::PlatformParams::DEFAULT).unwrap();
    let want = rig.slider_forces(&rig.platform, &motion, &Wrench::default()).unwrap();
    for i in 0..6 {
        assert!((got.forces[i] - want[i]).abs() <= 1e-10 * want.amax(), "F{}: {} vs {}", i + 1, got.forces[i], want[i]);
    }
}

#[test]
fn unreachable_poses_name_the_chain_like_the_model() {
    let rig = built_rig();
    let mut rng = SplitMix64::new(9);
    let mut unreachable = 0;
    for _ in 0..2000 {
        let q: [f64; 6] = rng.vector6([0.8, 0.8, 0.8, 0.8, 0.8, 0.8]).into();
        let reference = rig.slider_positions(&Vector6::from(q));
        let generated = BuiltRig::positions(&q);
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
    let mut motion = Motion::default();
    motion.qd[4] = f64::NAN;
    let error = BuiltRig::evaluate(&motion, &[0.0; 6], &psu6_rig::PlatformParams::DEFAULT).unwrap_err();
    assert_eq!(error, "input `pitch_dot` is not finite");
    let mut params = psu6_rig::PlatformParams::DEFAULT;
    params.ixz = f64::INFINITY;
    let error = BuiltRig::evaluate(&Motion::default(), &[0.0; 6], &params).unwrap_err();
    assert_eq!(error, "input `platform_Ixz` is not finite");
}

#[test]
fn huge_finite_inputs_are_not_reported_as_non_finite() {
    // The one-compare finiteness probe must not mistake large values for infinities.
    let mut motion = Motion::default();
    motion.qd[0] = 1e300;
    let error =
        BuiltRig::evaluate(&motion, &[1e300, 0.0, 0.0, 0.0, 0.0, -1e300], &psu6_rig::PlatformParams::DEFAULT).err();
    assert!(!error.as_deref().unwrap_or("").contains("not finite"), "{error:?}");
}
