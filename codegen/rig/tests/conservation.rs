//! The generated Lagrange forces against conservation laws, with the model's energies (sums of
//! ½mv², ½ωᵀIω and weights over the bodies, not its Newton–Euler path):
//!
//! - power balance along smooth 6-DOF motions: ΣF·ṡ + P_load = d(K + P)/dt;
//! - statics at rest: Jᵀ·F = ∂P/∂q.
//!
//! For the built rig and for the skew rig (tilted rails, so the sliders' weight does work).

use nalgebra::{Vector3, Vector6};
use psu6_model::sample::{random_motion, MultiSine, SplitMix64};
use psu6_model::{Motion, PlatformInertia, Rig, Wrench};

#[macro_use]
mod common;

psu6_rig::generated_module!(skew_rig, "skew_rig.rs");

/// A generated rig's `evaluate`: (s_dot, J, F) of a motion, load and platform.
type Evaluate = fn(&Motion, &Wrench, &PlatformInertia) -> ([f64; 6], [[f64; 6]; 6], [f64; 6]);

macro_rules! evaluator {
    ($module:ident) => {
        |motion: &Motion, load: &Wrench, p: &PlatformInertia| {
            let params = platform_params!($module, p);
            let load = [load.force.x, load.force.y, load.force.z, load.moment.x, load.moment.y, load.moment.z];
            let r = $module::evaluate(&motion.q.into(), &motion.qd.into(), &motion.qdd.into(), &load, &params)
                .unwrap_or_else(|e| panic!("{e} at {motion:?}"));
            (r.s_dot, r.jacobian, r.forces)
        }
    };
}

fn built_rig() -> (Rig, Evaluate) {
    (Rig::from_file(psu6_rig::GEOMETRY_SOURCE).unwrap(), evaluator!(psu6_rig))
}

fn skew_rig() -> (Rig, Evaluate) {
    let rig = Rig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/skew_rig.toml")).unwrap();
    (rig, evaluator!(skew_rig))
}

/// The file's platform with another mass and CoM: inertial values are run-time data.
fn random_platform(rig: &Rig, rng: &mut SplitMix64) -> PlatformInertia {
    let mut platform = rig.platform.clone();
    platform.mass *= 1.0 + 0.5 * rng.symmetric();
    platform.com += 0.05 * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
    platform
}

fn check_power_balance((rig, evaluate): (Rig, Evaluate), seed: u64) {
    let mut rng = SplitMix64::new(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..5 {
        let platform = random_platform(&rig, &mut rng);
        let load = Wrench {
            force: 300.0 * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
            moment: 60.0 * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
        };
        let motion = MultiSine::random(&mut rng);
        let energy = |t: f64| rig.energies(&platform, &motion.at(t)).unwrap().total();
        let h = 1e-3;
        for k in 0..40 {
            let t = 0.05 * k as f64;
            let (s_dot, _, forces) = evaluate(&motion.at(t), &load, &platform);
            let actuator_power: f64 = forces.iter().zip(&s_dot).map(|(f, v)| f * v).sum();
            let load_power = rig.load_power(&motion.at(t), &load).unwrap();
            // Five-point stencil: truncation O(h⁴).
            let energy_rate =
                (energy(t - 2.0 * h) - 8.0 * energy(t - h) + 8.0 * energy(t + h) - energy(t + 2.0 * h)) / (12.0 * h);
            let scale = forces.iter().zip(&s_dot).map(|(f, v)| (f * v).abs()).sum::<f64>() + load_power.abs();
            let error = (actuator_power + load_power - energy_rate).abs() / scale;
            assert!(error < 1e-6, "t = {t}: ΣF·ṡ + P_load = {} but dE/dt = {energy_rate}", actuator_power + load_power);
            worst = worst.max(error);
        }
    }
    println!("{}: power balance worst relative error {worst:.1e}", rig.name);
}

#[test]
fn power_balance_of_the_built_rig() {
    check_power_balance(built_rig(), 1);
}

#[test]
fn power_balance_of_the_skew_rig() {
    check_power_balance(skew_rig(), 2);
}

fn check_statics((rig, evaluate): (Rig, Evaluate), seed: u64) {
    let mut rng = SplitMix64::new(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let platform = random_platform(&rig, &mut rng);
        let at_rest = Motion::at_rest(random_motion(&rig, &mut rng).q);
        let (_, jacobian, forces) = evaluate(&at_rest, &Wrench::default(), &platform);
        let potential = |dq: Vector6<f64>| rig.energies(&platform, &Motion::at_rest(at_rest.q + dq)).unwrap().potential;
        let h = 1e-6;
        let gradient = Vector6::from_fn(|j, _| {
            let step = Vector6::from_fn(|i, _| if i == j { h } else { 0.0 });
            (potential(step) - potential(-step)) / (2.0 * h)
        });
        let generalized = Vector6::from_fn(|j, _| (0..6).map(|i| jacobian[i][j] * forces[i]).sum::<f64>());
        let error = (generalized - gradient).amax() / gradient.amax();
        assert!(error < 1e-6, "Jᵀ·F = {generalized} but ∂P/∂q = {gradient} at {at_rest:?}");
        worst = worst.max(error);
    }
    println!("{}: statics worst relative error {worst:.1e}", rig.name);
}

#[test]
fn statics_of_the_built_rig() {
    check_statics(built_rig(), 3);
}

#[test]
fn statics_of_the_skew_rig() {
    check_statics(skew_rig(), 4);
}
