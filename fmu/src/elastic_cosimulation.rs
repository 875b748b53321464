//! The elastic FMU's co-simulation, through the FMI 2 and FMI 3 C APIs, against a tight
//! reference integration of the numeric Newton–Euler model (psu6-model, classic Runge–Kutta
//! at 10 µs) with the same command: the inputs at each step's start, extrapolated over it.

use nalgebra::Vector6;
use psu6_model::elastic::{self, Spring};
use psu6_model::signals::elastic::TABLE;
use psu6_model::signals::Key;
use psu6_model::{motion, Motion, Rig, Wrench};

const STEP: f64 = 1e-3;
const STEPS: usize = 300;

/// The paper's pitch case (10°, 1 Hz) under a constant load.
fn pitch(t: f64) -> Motion {
    motion::pure_pitch(10f64.to_radians(), 1.0, t)
}

fn load() -> Wrench {
    Wrench { force: [40.0, 0.0, -60.0].into(), moment: [0.0, 12.0, 0.0].into() }
}

/// The command of the step that starts at `start`: that step's inputs, extrapolated.
fn held(start: f64, t: f64) -> Motion {
    let at = pitch((start / STEP + 1e-9).floor() * STEP);
    let tau = t - (start / STEP + 1e-9).floor() * STEP;
    Motion { q: at.q + tau * (at.qd + 0.5 * tau * at.qdd), qd: at.qd + tau * at.qdd, qdd: at.qdd }
}

/// F, N and the pose error at every communication point after the start.
type Run = Vec<[Vector6<f64>; 3]>;

/// The rig the library was generated for (PSU6_GEOMETRY at build time, default the wind tunnel).
fn built_rig() -> Rig {
    let rig = std::env::var_os("PSU6_GEOMETRY").map_or_else(Rig::wind_tunnel, |path| Rig::from_file(path).unwrap());
    assert_eq!(psu6_model::fingerprint(&rig), psu6_equations::FINGERPRINT, "the library's rig");
    rig
}

fn reference() -> Run {
    let rig = built_rig();
    let spring = Spring::of(&rig).unwrap();
    let every = 100;
    let samples = elastic::integrate(
        &rig,
        &rig.platform,
        &spring,
        held,
        |_| load(),
        (STEPS as f64 * STEP, STEP / every as f64, every),
    )
    .unwrap();
    samples[1..].iter().map(|s| [s.response.forces, s.response.tensions, s.state.q - s.commanded.q]).collect()
}

fn inputs_at(t: f64) -> (Vec<u32>, Vec<f64>) {
    let motion = pitch(t);
    let values = psu6_model::signals::rigid::inputs(&motion, &load());
    (TABLE.range(Key::Pose).start as u32..TABLE.range(Key::Load).end as u32).zip(values).unzip()
}

fn outputs(read: impl Fn(Key) -> Vector6<f64>) -> [Vector6<f64>; 3] {
    [read(Key::SliderForce), read(Key::StrutTension), read(Key::PoseError)]
}

/// The FMI 2 FMU at `tolerance` (None: its default).
fn fmi2_run(tolerance: Option<f64>) -> Run {
    use crate::fmi2::*;
    let c = instantiate_quietly(crate::model::Which::Elastic, "elastic");
    let set = |t: f64| {
        let (refs, values) = inputs_at(t);
        assert_eq!(unsafe { fmi2SetReal(c, refs.as_ptr(), refs.len(), values.as_ptr()) }, 0);
    };
    let read = |key: Key| {
        let refs: Vec<u32> = TABLE.range(key).map(|i| i as u32).collect();
        let mut values = [0.0; 6];
        assert_eq!(unsafe { fmi2GetReal(c, refs.as_ptr(), 6, values.as_mut_ptr()) }, 0);
        Vector6::from(values)
    };
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
    assert_eq!(fmi2EnterInitializationMode(c), 0);
    if let Some(tolerance) = tolerance {
        let vr = psu6_model::signals::elastic::INTEGRATOR_TOLERANCE as u32;
        assert_eq!(unsafe { fmi2SetReal(c, &vr, 1, &tolerance) }, 0);
    }
    set(0.0);
    assert_eq!(fmi2ExitInitializationMode(c), 0);
    let mut run = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        assert_eq!(fmi2DoStep(c, k as f64 * STEP, STEP, 1), 0, "step {k}");
        // The next inputs before reading: the reference's sample at t starts the next piece.
        set((k + 1) as f64 * STEP);
        run.push(outputs(read));
    }
    unsafe { fmi2FreeInstance(c) };
    run
}

/// Worst |FMU − reference| over the run, relative to the largest |reference|, for F, N and the
/// pose error.
fn mismatch(fmu: &Run, reference: &Run) -> [f64; 3] {
    std::array::from_fn(|k| {
        let worst = fmu.iter().zip(reference).map(|(a, b)| (a[k] - b[k]).amax()).fold(0.0, f64::max);
        worst / reference.iter().map(|b| b[k].amax()).fold(0.0, f64::max)
    })
}

#[test]
#[cfg_attr(debug_assertions, ignore = "seconds in release, minutes in debug")]
fn co_simulation_reproduces_a_tight_reference_integration() {
    let reference = reference();
    let [forces, tensions, pose] = mismatch(&fmi2_run(Some(1e-9)), &reference);
    eprintln!("integrator_tolerance 1e-9: F {forces:.2e}, N {tensions:.2e}, pose error {pose:.2e} of their largest");
    assert!(forces < 1e-6 && tensions < 1e-6 && pose < 1e-4);
    let [forces, tensions, pose] = mismatch(&fmi2_run(None), &reference);
    eprintln!("default integrator_tolerance: F {forces:.2e}, N {tensions:.2e}, pose error {pose:.2e} of their largest");
    assert!(forces < 1e-4, "{forces:e}");
}

/// A motion of constant acceleration in all six axes from a moving start: its extrapolation
/// over every step is exact, so the command has no jumps and the energy balance holds.
fn accelerating(t: f64) -> Motion {
    let (v, a) = (Vector6::new(0.02, -0.01, 0.03, 0.1, -0.2, 0.15), Vector6::new(0.3, 0.2, -0.4, 1.5, 1.0, -1.2));
    Motion { q: v * t + 0.5 * a * t * t, qd: v + a * t, qdd: a }
}

/// With c = 0 the change of kinetic, gravity and spring energy equals the sliders' work plus
/// the load's, along the FMU's own integration, to the quadrature's accuracy, at the default
/// tolerance as at a tight one; energies of a platform 0.1% heavier show as a mismatch many
/// times that.
#[test]
#[cfg_attr(debug_assertions, ignore = "seconds in release, minutes in debug")]
fn without_damping_the_fmus_integration_balances_energy_and_work() {
    use crate::fmi2::*;
    let rig = built_rig();
    let spring = Spring { damping: 0.0, ..Spring::of(&rig).unwrap() };
    let steps = 200;
    let run = |tolerance: f64, energy_platform: &psu6_model::PlatformInertia| -> f64 {
        let c = instantiate_quietly(crate::model::Which::Elastic, "energy");
        let set = |refs: &[u32], values: &[f64]| {
            assert_eq!(unsafe { fmi2SetReal(c, refs.as_ptr(), refs.len(), values.as_ptr()) }, 0);
        };
        let get = |key: Key| {
            let refs: Vec<u32> = TABLE.range(key).map(|i| i as u32).collect();
            let mut values = [0.0; 6];
            assert_eq!(unsafe { fmi2GetReal(c, refs.as_ptr(), 6, values.as_mut_ptr()) }, 0);
            Vector6::from(values)
        };
        let inputs = |t: f64| {
            let values = psu6_model::signals::rigid::inputs(&accelerating(t), &load());
            let refs: Vec<u32> = (TABLE.range(Key::Pose).start as u32..TABLE.range(Key::Load).end as u32).collect();
            set(&refs, &values);
        };
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        let parameters = [
            psu6_model::signals::elastic::SPRING_PARAMETERS.start as u32 + 1,
            psu6_model::signals::elastic::INTEGRATOR_TOLERANCE as u32,
        ];
        set(&parameters, &[0.0, tolerance]);
        inputs(0.0);
        assert_eq!(fmi2ExitInitializationMode(c), 0);
        // Energy and power at each communication point.
        let mut energy = Vec::new();
        let mut power = Vec::new();
        for k in 0..=steps {
            let t = k as f64 * STEP;
            if k > 0 {
                assert_eq!(fmi2DoStep(c, t - STEP, STEP, 1), 0);
            }
            let state = elastic::State { q: get(Key::ActualPose), q_dot: get(Key::ActualPoseRate) };
            let sliders = rig.slider_command(&accelerating(t)).unwrap();
            energy.push(rig.elastic_energies(energy_platform, &spring, &state, &sliders).total());
            power.push(get(Key::SliderForce).dot(&sliders.s_dot) + rig.elastic_load_power(&state, &load()));
        }
        unsafe { fmi2FreeInstance(c) };
        // Simpson's rule over pairs of steps.
        let work: f64 =
            (0..steps).step_by(2).map(|k| STEP / 3.0 * (power[k] + 4.0 * power[k + 1] + power[k + 2])).sum();
        let scale: f64 = power.iter().map(|p| p.abs() * STEP).sum();
        ((energy[steps] - energy[0]) - work).abs() / scale
    };
    let default = run(crate::facts::DEFAULT_INTEGRATOR_TOLERANCE, &rig.platform);
    let tight = run(1e-9, &rig.platform);
    let wrong = run(1e-9, &psu6_model::PlatformInertia { mass: rig.platform.mass * 1.001, ..rig.platform.clone() });
    eprintln!(
        "energy mismatch (relative to ∫|P|dt): {default:.2e} at the default integrator_tolerance, {tight:.2e} at 1e-9, {wrong:.2e} with a platform 0.1% heavier"
    );
    assert!(default < 1.5e-6 && tight < 1.5e-6, "{default:e}, {tight:e}");
    assert!(wrong > 10.0 * default.max(tight), "{wrong:e}");
}
