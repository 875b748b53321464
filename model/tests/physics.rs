//! The numeric model against statics, symmetry, finite differences and the power balance.

use nalgebra::{Vector3, Vector6};
use psu6_model::mobility::{gruebler_count, numeric_mobility};
use psu6_model::motion::pure_pitch;
use psu6_model::sample::{power_balance_error, random_motion, random_platform, MultiSine, SplitMix64};
use psu6_model::{Motion, Rig, Wrench};

fn relative_error(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

#[test]
fn static_forces_at_home_match_the_default_rig() {
    let rig = Rig::wind_tunnel();
    let forces = rig.slider_forces(&rig.platform, &Motion::default(), &Wrench::default()).unwrap();
    let expected = [-45.2149, 34.0545, 11.1604];
    for (i, want) in expected.iter().enumerate() {
        assert!((forces[i] - want).abs() < 5e-5, "F{} = {} (want {want})", i + 1, forces[i]);
        assert!(relative_error(forces[i + 3], forces[i], forces[i].abs()) < 1e-12, "F{} ≠ F{}", i + 4, i + 1);
    }
}

#[test]
fn static_forces_balance_the_weight() {
    // At rest Jᵀ·F = ∂P/∂q. At home, with horizontal rails, raising O0 by δz lifts the platform
    // CoM by δz and each strut CoM by f·δz; pitching by δβ lowers a point at platform x by x·δβ.
    let rig = Rig::wind_tunnel();
    let q = Vector6::zeros();
    let forces = rig.slider_forces(&rig.platform, &Motion::at_rest(q), &Wrench::default()).unwrap();
    let generalized = rig.jacobian(&q).unwrap().transpose() * forces;
    let g = 9.81;
    let f = rig.strut.com_fraction;
    let (platform, strut) = (rig.platform.mass, rig.strut.mass);
    let joint_x_sum: f64 = rig.chains.iter().map(|c| c.joint.x).sum();
    let joint_y_sum: f64 = rig.chains.iter().map(|c| c.joint.y).sum();
    let expected = [
        0.0,
        0.0,
        (platform + 6.0 * f * strut) * g,
        g * (platform * rig.platform.com.y + f * strut * joint_y_sum),
        -g * (platform * rig.platform.com.x + f * strut * joint_x_sum),
        0.0,
    ];
    for (k, want) in expected.iter().enumerate() {
        assert!((generalized[k] - want).abs() < 1e-9 * expected[2], "Q[{k}] = {} (want {want})", generalized[k]);
    }
}

#[test]
fn static_forces_are_the_potential_gradient_at_random_poses() {
    let rig = Rig::wind_tunnel();
    let mut rng = SplitMix64::new(5);
    let h = 1e-5;
    for _ in 0..100 {
        let q = random_motion(&rig, &mut rng).q;
        let forces = rig.slider_forces(&rig.platform, &Motion::at_rest(q), &Wrench::default()).unwrap();
        let generalized = rig.jacobian(&q).unwrap().transpose() * forces;
        let potential = |q: Vector6<f64>| rig.energies(&rig.platform, &Motion::at_rest(q)).unwrap().potential;
        for k in 0..6 {
            let mut plus = q;
            let mut minus = q;
            plus[k] += h;
            minus[k] -= h;
            let gradient = (potential(plus) - potential(minus)) / (2.0 * h);
            let error = relative_error(generalized[k], gradient, generalized.amax());
            assert!(error < 1e-7, "Q[{k}] = {} but ∂P/∂q = {gradient} at {q:?}", generalized[k]);
        }
    }
}

#[test]
fn pure_pitch_is_symmetric_across_the_xz_plane() {
    let rig = Rig::wind_tunnel();
    for k in 0..=2000 {
        let t = k as f64 * 1e-3;
        let motion = pure_pitch(10f64.to_radians(), 1.0, t);
        let kin = rig.kinematics(&motion).unwrap();
        let s = kin.slider_positions();
        let forces = rig.inverse_dynamics(&rig.platform, &kin, &Wrench::default()).unwrap();
        for i in 0..3 {
            assert!((s[i] - s[i + 3]).abs() < 1e-12, "t = {t}: L{} ≠ L{}", i + 1, i + 4);
            let scale = forces.amax();
            assert!(relative_error(forces[i], forces[i + 3], scale) < 1e-12, "t = {t}: F{} ≠ F{}", i + 1, i + 4);
        }
    }
}

#[test]
fn jacobian_matches_central_differences_of_the_inverse_position() {
    let rig = Rig::wind_tunnel();
    let mut rng = SplitMix64::new(7);
    let h = 1e-6;
    for _ in 0..200 {
        let q = random_motion(&rig, &mut rng).q;
        let jacobian = rig.jacobian(&q).unwrap();
        for k in 0..6 {
            let mut plus = q;
            let mut minus = q;
            plus[k] += h;
            minus[k] -= h;
            let column = (rig.slider_positions(&plus).unwrap() - rig.slider_positions(&minus).unwrap()) / (2.0 * h);
            let error = (column - jacobian.column(k)).amax() / jacobian.amax();
            assert!(error < 1e-6, "column {k} at {q:?}: relative error {error:e}");
        }
    }
}

#[test]
fn slider_rates_are_time_derivatives_of_the_positions() {
    // ṡ and s̈ against differences of s along a smooth trajectory.
    let rig = Rig::wind_tunnel();
    let trajectory = MultiSine::random(&mut SplitMix64::new(11));
    let h = 1e-4;
    for k in 0..50 {
        let t = 0.04 * k as f64;
        let kin = rig.kinematics(&trajectory.at(t)).unwrap();
        let s = |t: f64| rig.slider_positions(&trajectory.at(t).q).unwrap();
        let velocity = (s(t + h) - s(t - h)) / (2.0 * h);
        let acceleration = (s(t + h) - 2.0 * s(t) + s(t - h)) / (h * h);
        let v_error = (velocity - kin.slider_velocities()).amax() / kin.slider_velocities().amax();
        let a_error = (acceleration - kin.slider_accelerations()).amax() / kin.slider_accelerations().amax();
        assert!(v_error < 1e-6, "t = {t}: ṡ relative error {v_error:e}");
        assert!(a_error < 1e-5, "t = {t}: s̈ relative error {a_error:e}");
    }
}

fn check_power_balance(load: &Wrench, seed: u64) {
    let rig = Rig::wind_tunnel();
    let mut rng = SplitMix64::new(seed);
    for _ in 0..5 {
        let platform = random_platform(&rig.platform, &mut rng);
        let trajectory = MultiSine::random(&mut rng);
        let (error, t) = power_balance_error(&rig, &platform, &trajectory, load, |motion| {
            let kin = rig.kinematics(motion).unwrap();
            let forces = rig.inverse_dynamics(&platform, &kin, load).unwrap();
            (forces.into(), kin.slider_velocities().into())
        });
        assert!(error < 1e-6, "t = {t}: ΣF·ṡ + P_load − dE/dt is {error:e} of the powers");
    }
}

#[test]
fn power_balance_without_load() {
    check_power_balance(&Wrench::default(), 1);
}

#[test]
fn power_balance_with_an_aerodynamic_load() {
    let load = Wrench { force: Vector3::new(120.0, -40.0, 300.0), moment: Vector3::new(15.0, -30.0, 8.0) };
    check_power_balance(&load, 2);
}

#[test]
fn mobility_is_six() {
    assert_eq!(gruebler_count().mobility, 6);
    let rig = Rig::wind_tunnel();
    let mut rng = SplitMix64::new(3);
    for _ in 0..20 {
        let q = random_motion(&rig, &mut rng).q;
        assert_eq!(numeric_mobility(&rig, &q).unwrap(), 6, "at {q:?}");
    }
}
