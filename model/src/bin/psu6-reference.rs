//! Writes the numeric (Newton–Euler) reference of the pure-pitch case as CSV, for the FMU tests:
//!
//! `psu6-reference [--geometry FILE] [--out FILE] [--set platform_mass=30 ...] [--held] [--amplitude DEG]`
//!
//! Columns: time, the 18 pose inputs, L1..L6, L1_dot.., L1_ddot.., F1..F6; 10° (or `--amplitude`;
//! 0 holds the home pose) at 1 Hz over 2 s every 1 ms, no load. Values are printed exactly (shortest round-trip form). With
//! `--held`, each row after the first is for the previous row's motion extrapolated over the
//! 1 ms (pose q + q̇·h + ½·q̈·h², rate q̇ + q̈·h): what a co-simulation FMU reports after a step.

use std::io::Write;
use std::process::ExitCode;

use psu6_model::geometry::DEFAULT_GEOMETRY_PATH;
use psu6_model::signals::{rigid, Key};
use psu6_model::{motion, Motion, PlatformInertia, Rig, Wrench};

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let (mut geometry, mut out, mut settings, mut held) = (DEFAULT_GEOMETRY_PATH.to_string(), None, Vec::new(), false);
    let mut amplitude_deg: f64 = 10.0;
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{arg} needs a value"));
        match arg.as_str() {
            "--geometry" => geometry = value()?,
            "--out" => out = Some(value()?),
            "--set" => settings.push(value()?),
            "--held" => held = true,
            "--amplitude" => {
                let text = value()?;
                amplitude_deg = text.parse().map_err(|_| format!("--amplitude {text}: not a number of degrees"))?;
            }
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    let rig = Rig::from_file(&geometry).map_err(|e| e.to_string())?;
    let mut values = rig.platform.values();
    let parameters = rigid::TABLE.range(Key::Platform);
    for setting in &settings {
        let (name, value) = setting.split_once('=').ok_or_else(|| format!("--set {setting}: expected name=value"))?;
        let value: f64 = value.parse().map_err(|_| format!("--set {setting}: {value:?} is not a number"))?;
        match rigid::TABLE.find(name).filter(|i| parameters.contains(i)) {
            Some(index) => values[index - parameters.start] = value,
            None => return Err(format!("--set {setting}: unknown parameter {name:?}")),
        }
    }
    let platform = PlatformInertia::from_values(&values);
    platform.validate().map_err(|(key, message)| format!("platform {key}: {message}"))?;

    let mut text = rigid::csv_columns().join(",");
    text.push('\n');
    for k in 0..=2000 {
        let (t, h) = (k as f64 * 1e-3, 1e-3);
        let pitch = |t: f64| motion::pure_pitch(amplitude_deg.to_radians(), 1.0, t);
        let m = match (held, k) {
            (true, 1..) => {
                let p = pitch(t - h);
                Motion { q: p.q + h * (p.qd + 0.5 * h * p.qdd), qd: p.qd + h * p.qdd, qdd: p.qdd }
            }
            _ => pitch(t),
        };
        let kin = rig.kinematics(&m).map_err(|e| format!("t = {t} s: {e}"))?;
        let forces =
            rig.inverse_dynamics(&platform, &kin, &Wrench::default()).map_err(|e| format!("t = {t} s: {e}"))?;
        let columns =
            [m.q, m.qd, m.qdd, kin.slider_positions(), kin.slider_velocities(), kin.slider_accelerations(), forces];
        text += &format!("{t:?}");
        for value in columns.iter().flat_map(|c| c.iter()) {
            text += &format!(",{value:?}");
        }
        text.push('\n');
    }
    match out {
        Some(path) => std::fs::write(&path, text).map_err(|e| format!("{path}: {e}")),
        None => std::io::stdout().write_all(text.as_bytes()).map_err(|e| e.to_string()),
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
