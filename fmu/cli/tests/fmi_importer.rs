//! The packaged FMUs through the `fmi` crate (an importer we do not write), stepped through the
//! pitch case and checked against the numeric Newton–Euler model at the time each output is
//! reported.
//!
//! Needs the `importer` feature (libclang) and `target/fmu/wind_tunnel{,_fmi3}.fmu` (built by
//! `bash tests/run.sh`, or `cargo run --release --bin psu6 -- fmu`); without them it skips.

#![cfg(feature = "importer")]

mod common;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation as _, Common as _, Fmi3Model as _, GetSet as _};
use psu6_model::signals::{rigid::TABLE, Key};
use psu6_model::{motion, Motion, Rig, Wrench};

const STEP: f64 = 1e-3;
const STEPS: usize = 400;

/// Value references (signal indices) of groups.
fn refs(keys: &[Key]) -> Vec<u32> {
    keys.iter().flat_map(|&key| TABLE.range(key)).map(|i| i as u32).collect()
}

/// Pose, rates, accelerations at time t.
fn pitch_inputs(t: f64) -> (Vec<u32>, Vec<f64>) {
    let m = pitch(t);
    let values = m.q.iter().chain(m.qd.iter()).chain(m.qdd.iter()).copied().collect();
    (refs(&[Key::Pose, Key::PoseRate, Key::PoseAcceleration]), values)
}

fn output_refs() -> Vec<u32> {
    refs(&[Key::SliderPosition, Key::SliderForce])
}

fn pitch(t: f64) -> Motion {
    motion::pure_pitch(10f64.to_radians(), 1.0, t)
}

/// Reference L1..L6 and F1..F6 of a motion.
fn reference(rig: &Rig, m: &Motion) -> Vec<f64> {
    let kin = rig.kinematics(m).unwrap();
    let forces = rig.inverse_dynamics(&rig.platform, &kin, &Wrench::default()).unwrap();
    kin.slider_positions().iter().chain(forces.iter()).copied().collect()
}

fn assert_close(got: &[f64], want: &[f64], t: f64, tolerance: f64) {
    let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= tolerance * scale, "t = {t}: {g} vs {w}");
    }
}

/// After the step from t the outputs are those of the inputs' motion extrapolated to t + h
/// (exactly). That is the motion at t + h but for O(h³) in the pose, so the slider positions
/// agree with those at t + h to that order; the forces, whose acceleration is held, to O(h).
fn assert_after_step(rig: &Rig, got: &[f64], t: f64) {
    let m = pitch(t);
    let ahead = Motion { q: m.q + STEP * (m.qd + 0.5 * STEP * m.qdd), qd: m.qd + STEP * m.qdd, qdd: m.qdd };
    assert_close(got, &reference(rig, &ahead), t, 1e-9);
    let at_end = reference(rig, &pitch(t + STEP));
    assert_close(&got[..6], &at_end[..6], t, 1e-8);
    assert_close(&got[6..], &at_end[6..], t, 1e-2);
}

#[test]
fn fmi2_co_simulation_through_the_fmi_crate() {
    let rig = Rig::wind_tunnel();
    let Some(fmu) = common::built_fmu("wind_tunnel.fmu") else { return };
    let import: Fmi2Import = fmi::import::from_path(fmu).unwrap();
    let mut instance = import.instantiate_cs("psu6", false, true).unwrap();
    instance.setup_experiment(None, 0.0, None).unwrap();
    instance.enter_initialization_mode().unwrap();
    instance.exit_initialization_mode().unwrap();
    let outputs = output_refs();
    let mut values = vec![0.0; outputs.len()];
    for k in 0..STEPS {
        let t = k as f64 * STEP;
        let (refs, inputs) = pitch_inputs(t);
        instance.set_real(&refs, &inputs).unwrap();
        instance.do_step(t, STEP, true).unwrap();
        instance.get_real(&outputs, &mut values).unwrap();
        assert_after_step(&rig, &values, t);
    }
}

#[test]
fn fmi3_co_simulation_through_the_fmi_crate() {
    let rig = Rig::wind_tunnel();
    let Some(fmu) = common::built_fmu("wind_tunnel_fmi3.fmu") else { return };
    let import: Fmi3Import = fmi::import::from_path(fmu).unwrap();
    let mut instance = import.instantiate_cs("psu6", false, true, false, false, &[]).unwrap();
    instance.enter_initialization_mode(None, 0.0, None).unwrap();
    instance.exit_initialization_mode().unwrap();
    let outputs = output_refs();
    let mut values = vec![0.0; outputs.len()];
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    for k in 0..STEPS {
        let t = k as f64 * STEP;
        let (refs, inputs) = pitch_inputs(t);
        instance.set_float64(&refs, &inputs).unwrap();
        instance.do_step(t, STEP, true, &mut event, &mut terminate, &mut early, &mut last).unwrap();
        assert!((last - (t + STEP)).abs() < 1e-12 && !event && !terminate && !early);
        instance.get_float64(&outputs, &mut values).unwrap();
        assert_after_step(&rig, &values, t);
    }
}
