//! Deterministic random motion states inside a rig's workspace, for tests and benchmarks.

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};

use crate::dynamics::Wrench;
use crate::geometry::{PlatformInertia, Rig, MIN_STRUT_RAIL_ANGLE_DEG};
use crate::kinematics::Motion;

/// SplitMix64: a few lines, reproducible on every platform.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    pub fn vector6(&mut self, half_widths: [f64; 6]) -> Vector6<f64> {
        Vector6::from_fn(|i, _| half_widths[i] * self.symmetric())
    }
}

/// Half-widths of the sampled box: ±0.1 m, ±10° of pose.
pub const POSE_RANGE: [f64; 6] = [0.1, 0.1, 0.1, 0.1745, 0.1745, 0.1745];
/// ±0.5 m/s, ±1 rad/s.
pub const RATE_RANGE: [f64; 6] = [0.5, 0.5, 0.5, 1.0, 1.0, 1.0];
/// ±5 m/s², ±10 rad/s².
pub const ACCELERATION_RANGE: [f64; 6] = [5.0, 5.0, 5.0, 10.0, 10.0, 10.0];

/// Whether pose q is well inside the workspace: every chain reached within its stroke and
/// at least the validation angle away from the rail-perpendicular singularity.
pub fn in_workspace(rig: &Rig, q: &Vector6<f64>) -> bool {
    let Ok(kin) = rig.kinematics(&Motion::at_rest(*q)) else { return false };
    rig.chains.iter().zip(&kin.chains).all(|(chain, ck)| {
        ck.strut_rail_angle.to_degrees() >= MIN_STRUT_RAIL_ANGLE_DEG
            && chain.stroke.is_none_or(|[low, high]| (low..=high).contains(&ck.s))
    })
}

/// A random motion state whose pose lies in the workspace (rejection sampling).
pub fn random_motion(rig: &Rig, rng: &mut SplitMix64) -> Motion {
    loop {
        let q = rng.vector6(POSE_RANGE);
        if in_workspace(rig, &q) {
            return Motion { q, qd: rng.vector6(RATE_RANGE), qdd: rng.vector6(ACCELERATION_RANGE) };
        }
    }
}

/// q(t) = q0 + Σ a·sin(ωt + φ) per axis, three harmonics with random amplitudes, frequencies
/// (about 0.7, 1.7, 2.7 Hz) and phases, small enough to stay inside a rig's workspace: a smooth
/// 6-DOF motion with exact rates and accelerations.
#[derive(Clone, Debug)]
pub struct MultiSine {
    offset: Vector6<f64>,
    harmonics: Vec<(Vector6<f64>, f64, Vector6<f64>)>,
}

impl MultiSine {
    pub fn random(rng: &mut SplitMix64) -> MultiSine {
        use std::f64::consts::PI;
        let offset = rng.vector6([0.02, 0.02, 0.02, 0.03, 0.03, 0.03]);
        let harmonics = (0..3)
            .map(|k| {
                let amplitude = rng.vector6([0.02, 0.02, 0.02, 0.04, 0.04, 0.04]);
                let frequency = 2.0 * PI * (0.7 + k as f64 + 0.3 * rng.symmetric());
                (amplitude, frequency, rng.vector6([PI; 6]))
            })
            .collect();
        MultiSine { offset, harmonics }
    }

    pub fn at(&self, t: f64) -> Motion {
        let mut motion = Motion::at_rest(self.offset);
        for (a, w, phase) in &self.harmonics {
            for i in 0..6 {
                let angle = w * t + phase[i];
                motion.q[i] += a[i] * angle.sin();
                motion.qd[i] += a[i] * w * angle.cos();
                motion.qdd[i] -= a[i] * w * w * angle.sin();
            }
        }
        motion
    }
}

/// A physical platform near `base`: mass ±50 %, CoM ±5 cm, inertia rotated and rescaled
/// (the inertial values are run-time data, so tests vary them).
pub fn random_platform(base: &PlatformInertia, rng: &mut SplitMix64) -> PlatformInertia {
    loop {
        let axis = Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric());
        let rotation = Rotation3::new(axis).into_inner();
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

/// A random aerodynamic load up to `force` N and `moment` N·m per component.
pub fn random_load(rng: &mut SplitMix64, force: f64, moment: f64) -> Wrench {
    Wrench {
        force: force * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
        moment: moment * Vector3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()),
    }
}

/// The power balance ΣF·ṡ + P_load = d(K + P)/dt along `trajectory` at 40 times 0.05 s apart,
/// with the rig's energies and dE/dt by a five-point stencil (truncation O(h⁴)); `forces_and_rates`
/// gives F and ṡ of a motion from the method under test. Returns the worst relative mismatch
/// |ΣF·ṡ + P_load − dE/dt| / (Σ|F·ṡ| + |P_load|) and its time.
pub fn power_balance_error(
    rig: &Rig,
    platform: &PlatformInertia,
    trajectory: &MultiSine,
    load: &Wrench,
    forces_and_rates: impl Fn(&Motion) -> ([f64; 6], [f64; 6]),
) -> (f64, f64) {
    let energy = |t: f64| rig.energies(platform, &trajectory.at(t)).expect("the trajectory is reachable").total();
    // Truncation ~h⁴ (1e-5 of the powers at h = 1 ms where they nearly cancel), round-off ~ε·E/h.
    let h = 5e-4;
    let mut worst = (0.0, 0.0);
    for k in 0..40 {
        let t = 0.05 * k as f64;
        let motion = trajectory.at(t);
        let (forces, rates) = forces_and_rates(&motion);
        let actuator_power: f64 = forces.iter().zip(&rates).map(|(f, v)| f * v).sum();
        let load_power = rig.load_power(&motion, load).expect("the trajectory is reachable");
        let energy_rate =
            (energy(t - 2.0 * h) - 8.0 * energy(t - h) + 8.0 * energy(t + h) - energy(t + 2.0 * h)) / (12.0 * h);
        let scale = forces.iter().zip(&rates).map(|(f, v)| (f * v).abs()).sum::<f64>() + load_power.abs();
        let error = (actuator_power + load_power - energy_rate).abs() / scale;
        if error > worst.0 {
            worst = (error, t);
        }
    }
    worst
}

/// The default geometry file with a few random edits of the kinds that break parsers and
/// validators: numbers replaced by extremes or junk, arrays lengthened or emptied, tables
/// turned into arrays, lines dropped or repeated, characters deleted. For fuzzing.
pub fn mutated_geometry(rng: &mut SplitMix64) -> String {
    const REPLACEMENTS: [&str; 16] = [
        "1e308",
        "-1e308",
        "1e200",
        "0",
        "-0.0",
        "nan",
        "inf",
        "-inf",
        "1e-320",
        "\"junk\"",
        "[1, 2]",
        "[0.3, 0.06, 0.0, 12345.0, \"junk\"]",
        "true",
        "{ a = 1 }",
        "[[0,0,1], \"junk\"]",
        "12345678901234567890",
    ];
    let mut pick = |n: usize| (rng.next_u64() % n as u64) as usize;
    let mut lines: Vec<String> = crate::geometry::DEFAULT_GEOMETRY.lines().map(String::from).collect();
    for _ in 0..1 + pick(4) {
        let line = pick(lines.len());
        match pick(7) {
            // A value replaced.
            0..=2 => {
                if let Some(eq) = lines[line].find('=') {
                    let value = REPLACEMENTS[pick(REPLACEMENTS.len())];
                    lines[line] = format!("{}= {value}", &lines[line][..eq]);
                }
            }
            3 => {
                lines.remove(line);
            }
            4 => {
                let copy = lines[line].clone();
                lines.insert(line, copy);
            }
            5 => {
                let text = &mut lines[line];
                if !text.is_empty() {
                    let at = text.char_indices().nth(pick(text.chars().count())).map_or(0, |(i, _)| i);
                    text.remove(at);
                }
            }
            _ => {
                // A table header turned into a key with an array value.
                if lines[line].starts_with('[') && !lines[line].starts_with("[[") {
                    let name = lines[line].trim_matches(|c| c == '[' || c == ']').to_string();
                    lines[line] = format!("{name} = [1.0, \"x\", true]");
                }
            }
        }
    }
    let mut text = lines.join("\n");
    if pick(20) == 0 {
        text = text.replacen("name = \"wind_tunnel\"", &format!("name = \"{}\"", "n".repeat(1 + pick(100_000))), 1);
    }
    text
}
