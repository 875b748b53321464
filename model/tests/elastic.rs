//! The numeric elastic-strut model against physics: energy, the rigid limit, symmetry, and its
//! natural frequencies in two sets of coordinates.

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Vector3, Vector6};
use psu6_model::elastic::{self, Spring, State};
use psu6_model::sample::{self, SplitMix64};
use psu6_model::{motion, Motion, Rig, Wrench};

fn skew_rig() -> Rig {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../codegen/equations/tests/skew_rig.toml");
    Rig::from_file(path).unwrap()
}

fn relative(a: &Vector6<f64>, b: &Vector6<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

#[test]
fn the_default_rig_has_steel_struts() {
    let rig = Rig::wind_tunnel();
    let spring = Spring::of(&rig).unwrap();
    assert!((spring.stiffness - 2.1e11 * 2.3e-4 / 1.4).abs() < 1e-6);
    assert_eq!(spring.damping, 200.0);
}

/// With c = 0 the work of the sliders and the load equals the change of kinetic, gravity and
/// spring energy; the mismatch is the integrator's and shrinks with its step.
#[test]
fn without_damping_the_energy_balances_the_work() {
    let rig = Rig::wind_tunnel();
    let spring = Spring { damping: 0.0, ..Spring::of(&rig).unwrap() };
    let load = Wrench { force: Vector3::new(30.0, -20.0, 50.0), moment: Vector3::new(5.0, -8.0, 3.0) };
    let mismatch = |dt: f64| {
        let duration = 0.1;
        let samples = elastic::integrate(
            &rig,
            &rig.platform,
            &spring,
            |_, t| motion::sine6(2.0, 2.0, t),
            |_| load,
            (duration, dt, 1),
        )
        .unwrap();
        let power = |s: &elastic::Sample| {
            let sliders = rig.slider_command(&s.commanded).unwrap();
            s.response.forces.dot(&sliders.s_dot) + rig.elastic_load_power(&s.state, &load)
        };
        let energy = |s: &elastic::Sample| {
            let sliders = rig.slider_command(&s.commanded).unwrap();
            rig.elastic_energies(&rig.platform, &spring, &s.state, &sliders).total()
        };
        // Simpson's rule over pairs of steps.
        let powers: Vec<f64> = samples.iter().map(power).collect();
        let mut work = 0.0;
        for pair in (0..powers.len() - 2).step_by(2) {
            work += dt / 3.0 * (powers[pair] + 4.0 * powers[pair + 1] + powers[pair + 2]);
        }
        let change = energy(samples.last().unwrap()) - energy(&samples[0]);
        let scale: f64 = powers.iter().map(|p| p.abs() * dt).sum();
        (change - work).abs() / scale
    };
    let (coarse, fine) = (mismatch(1e-4), mismatch(5e-5));
    println!("energy mismatch: {coarse:.3e} at 0.1 ms, {fine:.3e} at 0.05 ms");
    assert!(fine < 1e-6, "{fine:e}");
    assert!(fine < coarse, "{fine:e} vs {coarse:e}");
}

/// The quasi-static forces tend to the rigid ones like 1/k.
#[test]
fn stiff_struts_give_the_rigid_forces() {
    for rig in [Rig::wind_tunnel(), skew_rig()] {
        let mut rng = SplitMix64::new(7);
        let commanded = sample::random_motion(&rig, &mut rng);
        let load = sample::random_load(&mut rng, 100.0, 20.0);
        let rigid = rig.slider_forces(&rig.platform, &commanded, &load).unwrap();
        let errors: Vec<f64> = [1e7, 1e8, 1e9]
            .iter()
            .map(|&stiffness| {
                let spring = Spring { stiffness, damping: 100.0 };
                let q = rig.quasi_static_pose(&rig.platform, &spring, &commanded, &load).unwrap();
                let sliders = rig.slider_command(&commanded).unwrap();
                let state = State { q, q_dot: commanded.qd };
                let response = rig.elastic_response(&rig.platform, &spring, &state, &sliders, &load).unwrap();
                assert!(relative(&response.q_ddot, &commanded.qdd) < 1e-8, "{}", rig.name);
                relative(&response.forces, &rigid)
            })
            .collect();
        println!("{}: force error at k = 1e7, 1e8, 1e9: {errors:?}", rig.name);
        for pair in errors.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!((8.0..12.5).contains(&ratio), "{}: {errors:?}", rig.name);
        }
    }
}

#[test]
fn the_quasi_static_start_is_an_equilibrium_to_the_last_digits() {
    let rig = Rig::wind_tunnel();
    let spring = Spring::of(&rig).unwrap();
    let commanded = motion::sine6(3.0, 1.0, 0.3);
    let load = Wrench { force: Vector3::new(200.0, 0.0, -400.0), moment: Vector3::new(0.0, 30.0, 0.0) };
    let q = rig.quasi_static_pose(&rig.platform, &spring, &commanded, &load).unwrap();
    let sliders = rig.slider_command(&commanded).unwrap();
    let response =
        rig.elastic_response(&rig.platform, &spring, &State { q, q_dot: commanded.qd }, &sliders, &load).unwrap();
    // The platform's acceleration error times its mass, against the rig's weight.
    let error = (response.q_ddot - commanded.qdd).amax() * rig.platform.mass;
    assert!(error < 1e-9 * rig.weight(&rig.platform), "{error:e}");
    let deflection = (q - commanded.q).amax();
    assert!(deflection > 1e-7 && deflection < 1e-3, "{deflection:e}");
}

/// Pure pitch on the mirror-symmetric default rig: mirror chains carry equal forces and the
/// platform never leaves the symmetry plane.
#[test]
fn pure_pitch_keeps_the_mirror_symmetry() {
    let rig = Rig::wind_tunnel();
    let spring = Spring::of(&rig).unwrap();
    let samples = elastic::integrate(
        &rig,
        &rig.platform,
        &spring,
        |_, t| motion::pure_pitch(10f64.to_radians(), 1.0, t),
        |_| Wrench::default(),
        (0.05, 1e-4, 10),
    )
    .unwrap();
    for s in &samples {
        let f = &s.response.forces;
        for i in 0..3 {
            assert!((f[i] - f[i + 3]).abs() < 1e-9 * f.amax(), "t = {}: {f:?}", s.t);
        }
        for lateral in [1, 3, 5] {
            assert!(s.state.q[lateral].abs() < 1e-14, "t = {}: {:?}", s.t, s.state.q);
        }
    }
    // And the elastic model does move: the pitch error is not zero.
    let pitch_error = samples.iter().map(|s| (s.state.q[4] - s.commanded.q[4]).abs()).fold(0.0, f64::max);
    assert!(pitch_error > 1e-7, "{pitch_error:e}");
}

/// The mass and stiffness matrices derived by hand in the CoM twist (v_C, ω), K_strut =
/// ½U̇ᵀ·m_U·U̇ at each joint, give the frequencies computed in q.
#[test]
fn natural_frequencies_do_not_depend_on_the_coordinates() {
    for rig in [Rig::wind_tunnel(), skew_rig()] {
        let spring = Spring::of(&rig).unwrap();
        let mut rng = SplitMix64::new(11);
        for _ in 0..20 {
            let commanded = sample::random_motion(&rig, &mut rng);
            let platform = sample::random_platform(&rig.platform, &mut rng);
            let sliders = rig.slider_command(&commanded).unwrap();
            // A deflected pose, as during a run.
            let q = commanded.q + 1e-4 * rng.vector6([1.0; 6]);
            let state = State { q, q_dot: commanded.qd };
            let in_q = rig.natural_frequencies(&platform, &spring, &state, &sliders).unwrap();

            let (o0, rot) = rig.placement(&q);
            let com = o0 + rot * platform.com;
            let mut mass = Matrix6::zeros();
            mass.fixed_view_mut::<3, 3>(0, 0).copy_from(&(platform.mass * Matrix3::identity()));
            mass.fixed_view_mut::<3, 3>(3, 3).copy_from(&(rot * platform.inertia * rot.transpose()));
            let mut stiffness = Matrix6::zeros();
            for (i, chain) in rig.chains.iter().enumerate() {
                let u = o0 + rot * chain.joint;
                let w = u - chain.rail_point - sliders.s[i] * chain.rail_direction;
                let n = w.normalize();
                // U̇ = v_C + ω × (U − C).
                let mut to_joint = Matrix3x6::zeros();
                to_joint.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
                to_joint.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-(u - com).cross_matrix()));
                mass += to_joint.transpose() * elastic::strut_mass_at_joint(&rig, &n, w.norm()) * to_joint;
                let gradient = to_joint.transpose() * n;
                stiffness += spring.stiffness * gradient * gradient.transpose();
            }
            let in_twist = elastic::generalized_frequencies(&mass, &stiffness).unwrap();
            for (a, b) in in_q.iter().zip(&in_twist) {
                assert!((a - b).abs() < 1e-9 * b, "{}: {in_q:?} vs {in_twist:?}", rig.name);
            }
            assert!(in_q[0] > 0.0 && in_q.windows(2).all(|p| p[0] <= p[1]), "{in_q:?}");
        }
    }
}

/// One degree of freedom by hand: a platform whose CoM is O0, held so that only z moves, with
/// struts of negligible mass, has ω² = k·Σn_z²/m. The full model's M and K restricted to z
/// must give exactly that.
#[test]
fn the_vertical_mode_of_a_held_platform_is_k_over_m() {
    let text = psu6_model::geometry::DEFAULT_GEOMETRY
        .replace("mass = 2.5 ", "mass = 1e-9 ")
        .replace("transverse_inertia = 0.40833333333333333", "transverse_inertia = 0.0")
        .replace("com = [0.05, 0.0, -0.03]", "com = [0.0, 0.0, 0.0]");
    let rig = Rig::from_toml_str(&text, "light_struts.toml").unwrap();
    let spring = Spring::of(&rig).unwrap();
    let commanded = Motion::default();
    let sliders = rig.slider_command(&commanded).unwrap();
    let state = State::default();
    let mass = rig.elastic_mass_matrix(&rig.platform, &spring, &state, &sliders);
    let (lengths, gradients) = rig.strut_lengths(&state.q, &sliders.s);
    let stiffness = spring.stiffness * gradients.transpose() * gradients;
    let sum_nz2: f64 = (0..6)
        .map(|i| {
            let chain = &rig.chains[i];
            let w = rig.home + chain.joint - chain.rail_point - sliders.s[i] * chain.rail_direction;
            (w.z / lengths[i]).powi(2)
        })
        .sum();
    let by_hand = (spring.stiffness * sum_nz2 / rig.platform.mass).sqrt() / (2.0 * std::f64::consts::PI);
    let restricted = (stiffness[(2, 2)] / mass[(2, 2)]).sqrt() / (2.0 * std::f64::consts::PI);
    println!("vertical mode: {by_hand:.6} Hz by hand, {restricted:.6} Hz from M and K");
    assert!((restricted - by_hand).abs() < 1e-6 * by_hand, "{restricted} vs {by_hand}");
}
