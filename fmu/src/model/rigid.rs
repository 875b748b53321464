//! The rigid model: inputs and parameters in, slider motion and forces out, through the
//! generated Lagrange code. Values are addressed by their index in the rigid model's signal
//! table (which the FMUs use as value references).

use super::{
    boolean, check_inputs, check_platform, describe, extrapolated, read_flags, read_numbers, real_group, state_body,
    state_header, track_stroke, AccessError, Settable,
};
use nalgebra::Matrix6;
use psu6_equations::Solution;
use psu6_model::signals::rigid::{self, TABLE};
use psu6_model::signals::Key;

/// The outputs, in table order, with what the generated code returns for them.
const OUTPUTS: [Key; 5] =
    [Key::SliderPosition, Key::SliderVelocity, Key::SliderAcceleration, Key::SliderForce, Key::JacobianCondition];

/// The whole state of one instance's rigid model (copied for FMU states).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidModel {
    /// Every Real signal by index: time, inputs, the last valid outputs, parameters (the Boolean
    /// `reachable`'s slot is unused).
    values: [f64; rigid::SIGNALS],
    reachable: bool,
    /// Which sliders were outside their stroke at the last valid evaluation.
    outside_stroke: [bool; 6],
    /// Inputs or parameters changed since the last evaluation.
    dirty: bool,
    /// When the inputs were last set: the outputs are those of the commanded motion
    /// extrapolated from then to the current time (a co-simulation step, or model exchange's
    /// time advancing between two sets of the inputs).
    inputs_time: f64,
}

impl Default for RigidModel {
    fn default() -> Self {
        let mut values = [0.0; rigid::SIGNALS];
        TABLE.write(&mut values, Key::Platform, &psu6_equations::PLATFORM_DEFAULT);
        values[rigid::MAX_JACOBIAN_CONDITION] = psu6_model::kinematics::DEFAULT_MAX_JACOBIAN_CONDITION;
        RigidModel { values, reachable: false, outside_stroke: [false; 6], dirty: true, inputs_time: 0.0 }
    }
}

fn condition_number(jacobian: &[[f64; 6]; 6]) -> f64 {
    psu6_model::kinematics::condition_number(&Matrix6::from_fn(|i, j| jacobian[i][j]))
}

impl RigidModel {
    pub fn time(&self) -> f64 {
        self.values[rigid::TIME]
    }

    pub fn set_time(&mut self, time: f64) {
        self.values[rigid::TIME] = time;
        self.dirty = true;
    }

    /// The start time: the inputs are the motion at it.
    pub fn start_at(&mut self, time: f64) {
        self.set_time(time);
        self.inputs_time = time;
    }

    /// A co-simulation step to `time`: the outputs are those of the commanded motion
    /// extrapolated over the step (the inputs held are the motion at the step's start).
    pub fn step_to(&mut self, time: f64) {
        self.set_time(time);
    }

    pub fn reachable(&self) -> bool {
        self.reachable
    }

    pub fn within_stroke(&self) -> bool {
        !self.outside_stroke.contains(&true)
    }

    /// Recomputes the outputs if anything changed. When that evaluation fails the Real outputs
    /// keep their last valid values, `reachable` is false and the message names the input or chain.
    /// A valid evaluation that takes a slider out of its stroke gives a notice naming the slider
    /// and by how much, once per excursion.
    pub fn update(&mut self) -> Result<Option<String>, String> {
        if !self.dirty {
            return Ok(None);
        }
        self.dirty = false;
        self.reachable = false;
        check_inputs(&TABLE, &self.values)?;
        let [q, q_dot, q_ddot, load] =
            [Key::Pose, Key::PoseRate, Key::PoseAcceleration, Key::Load].map(|key| TABLE.read(&self.values, key));
        let (q, q_dot) = extrapolated(&q, &q_dot, &q_ddot, self.time() - self.inputs_time);
        let platform = TABLE.read(&self.values, Key::Platform);
        let Solution { s, s_dot, s_ddot, jacobian, forces } =
            psu6_equations::evaluate(&q, &q_dot, &q_ddot, &load, &platform).map_err(|e| describe(&e))?;
        let condition = [condition_number(&jacobian)];
        let largest = self.values[rigid::MAX_JACOBIAN_CONDITION];
        if condition[0].is_nan() || condition[0] > largest {
            return Err(format!(
                "the Jacobian condition number {:.4e} exceeds max_jacobian_condition = {largest:e}: the pose is too near a singularity",
                condition[0]
            ));
        }
        let outputs: [&[f64]; 5] = [&s, &s_dot, &s_ddot, &forces, &condition];
        // Finite inputs can still overflow (rates of 1e200, say): never report that as valid.
        let groups: [(Key, &[f64]); 5] = std::array::from_fn(|i| (OUTPUTS[i], outputs[i]));
        if let Some((name, _)) = TABLE.first_non_finite(&groups) {
            return Err(format!("output {name} overflowed: the inputs are too large"));
        }
        for (key, group) in OUTPUTS.iter().zip(outputs) {
            TABLE.write(&mut self.values, *key, group);
        }
        self.reachable = true;
        let time = self.time();
        Ok(track_stroke(&mut self.outside_stroke, time, &s))
    }

    /// Checks the parameters before leaving initialization.
    pub fn check_parameters(&self) -> Result<(), String> {
        let largest = self.values[rigid::MAX_JACOBIAN_CONDITION];
        if !(largest >= 1.0 && largest.is_finite()) {
            return Err(format!("max_jacobian_condition: must be finite and at least 1, found {largest}"));
        }
        check_platform(&TABLE.read(&self.values, Key::Platform))
    }

    pub fn get_real(&self, vr: u32) -> Result<f64, AccessError> {
        real_group(&TABLE, vr).map(|_| self.values[vr as usize])
    }

    pub fn set_real(&mut self, vr: u32, value: f64, settable: Settable) -> Result<(), AccessError> {
        // The inputs are the commanded motion at this time, extrapolated from it.
        if super::settable(&TABLE, vr, settable)? {
            self.inputs_time = self.time();
        }
        self.values[vr as usize] = value;
        self.dirty = true;
        Ok(())
    }

    pub fn get_boolean(&self, vr: u32) -> Result<bool, AccessError> {
        boolean(&TABLE, vr, self.reachable, &self.outside_stroke)
    }

    /// Bytes of the whole model, for serialized FMU states.
    pub fn serialize(&self) -> Vec<u8> {
        let mut bytes = state_header(Self::MAGIC, Self::SERIALIZED_SIZE);
        for v in self.values.iter().chain([&self.inputs_time]) {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        bytes.extend([self.reachable, self.dirty].map(u8::from));
        bytes.extend(self.outside_stroke.map(u8::from));
        bytes
    }

    /// The model of serialized bytes, checked: this FMU's format and rig, finite numbers (inputs
    /// may be anything `SetReal` accepts), flags that are flags. The outputs are evaluated again
    /// before they are read, so a state cannot claim results its inputs do not give.
    pub fn from_bytes(bytes: &[u8]) -> Result<RigidModel, String> {
        let body = state_body(bytes, Self::MAGIC, Self::SERIALIZED_SIZE)?;
        let (values, rest) = read_numbers::<{ rigid::SIGNALS }>(&TABLE, body, (0, ""))?;
        let ([inputs_time], flags) = read_numbers::<1>(&TABLE, rest, (rigid::SIGNALS, "the inputs' time"))?;
        let [reachable, _, a, b, c, d, e, f] = read_flags::<8>(flags)?;
        Ok(RigidModel { values, reachable, dirty: true, outside_stroke: [a, b, c, d, e, f], inputs_time })
    }

    pub const MAGIC: &'static [u8] = b"psu6-fmu-state-5";
    /// Magic, rig fingerprint, values, inputs' time, flags (reachable, dirty, six outside-stroke).
    pub const SERIALIZED_SIZE: usize = 16 + 16 + 8 * rigid::SIGNALS + 8 + 2 + 6;
}
