//! The generated Lagrange forces against conservation laws, with the model's energies (sums of
//! ½mv², ½ωᵀIω and weights over the bodies, not its Newton–Euler path):
//!
//! - power balance along smooth 6-DOF motions: ΣF·ṡ + P_load = d(K + P)/dt;
//! - statics at rest: Jᵀ·F = ∂P/∂q.
//!
//! For the built rig and for the skew rig (tilted rails, so the sliders' weight does work).

use nalgebra::Vector6;
use psu6_model::sample::{power_balance_error, random_load, random_motion, random_platform, MultiSine, SplitMix64};
use psu6_model::{Motion, Wrench};

mod common;

use common::Generated;

fn check_power_balance(generated: Generated, seed: u64) {
    let rig = &generated.rig;
    let mut rng = SplitMix64::new(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..5 {
        let platform = random_platform(&rig.platform, &mut rng);
        let load = random_load(&mut rng, 300.0, 60.0);
        let trajectory = MultiSine::random(&mut rng);
        let (error, t) = power_balance_error(rig, &platform, &trajectory, &load, |motion| {
            let solution = generated.solve(motion, &load, &platform).unwrap_or_else(|e| panic!("{e} at {motion:?}"));
            (solution.forces, solution.s_dot)
        });
        assert!(error < 1e-6, "t = {t}: ΣF·ṡ + P_load − dE/dt is {error:e} of the powers");
        worst = worst.max(error);
    }
    println!("{}: power balance worst relative error {worst:.1e}", rig.name);
}

#[test]
fn power_balance_of_the_built_rig() {
    check_power_balance(common::built(), 1);
}

#[test]
fn power_balance_of_the_skew_rig() {
    check_power_balance(common::skew(), 2);
}

fn check_statics(generated: Generated, seed: u64) {
    let rig = &generated.rig;
    let mut rng = SplitMix64::new(seed);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let platform = random_platform(&rig.platform, &mut rng);
        let at_rest = Motion::at_rest(random_motion(rig, &mut rng).q);
        let solution = generated.solve(&at_rest, &Wrench::default(), &platform).unwrap();
        let (jacobian, forces) = (solution.jacobian, solution.forces);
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
    check_statics(common::built(), 3);
}

#[test]
fn statics_of_the_skew_rig() {
    check_statics(common::skew(), 4);
}
