//! Motion laws of the platform.

use std::f64::consts::PI;

use crate::kinematics::Motion;

/// The paper's pure pitch: β = amplitude·sin(2π·frequency·t), every other coordinate zero.
pub fn pure_pitch(amplitude: f64, frequency: f64, t: f64) -> Motion {
    let w = 2.0 * PI * frequency;
    let mut motion = Motion::default();
    motion.q[4] = amplitude * (w * t).sin();
    motion.qd[4] = amplitude * w * (w * t).cos();
    motion.qdd[4] = -amplitude * w * w * (w * t).sin();
    motion
}

/// Relative frequencies and phases of [`sine6`], per axis.
const SINE6: [(f64, f64); 6] = [(1.0, 0.0), (1.3, 0.7), (1.7, 1.9), (0.7, 0.3), (1.1, 2.4), (0.9, 4.1)];

/// A multi-sine in all six axes: angles ±`amplitude_deg`, translations ±`amplitude_deg`·2 mm,
/// each axis at its own multiple of `frequency` (Hz) and phase.
pub fn sine6(amplitude_deg: f64, frequency: f64, t: f64) -> Motion {
    let mut motion = Motion::default();
    for (axis, (ratio, phase)) in SINE6.iter().enumerate() {
        let a = if axis < 3 { amplitude_deg * 2e-3 } else { amplitude_deg.to_radians() };
        let w = 2.0 * PI * frequency * ratio;
        let angle = w * t + phase;
        motion.q[axis] = a * angle.sin();
        motion.qd[axis] = a * w * angle.cos();
        motion.qdd[axis] = -a * w * w * angle.sin();
    }
    motion
}
