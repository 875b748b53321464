//! Shared by the tests that run generated rigs against psu6-model: the built rig and the skew
//! rig, each with its generated functions.

#![allow(dead_code)]

use psu6_equations::{ElasticSolution, PoseError, Solution};
use psu6_model::elastic::{SliderMotion, Spring, State};
use psu6_model::{Motion, PlatformInertia, Rig, Wrench};

psu6_equations::generated_module!(pub skew_rig, "skew_rig.rs");

/// The generated `evaluate` of a rig (every rig's has this signature).
pub type Evaluate = fn(&[f64; 6], &[f64; 6], &[f64; 6], &[f64; 6], &[f64; 10]) -> Result<Solution, PoseError>;
pub type Positions = fn(&[f64; 6]) -> Result<[f64; 6], PoseError>;
/// A generated elastic function of the state (they all take these arguments).
pub type ElasticFunction<T> =
    fn(&[f64; 6], &[f64; 6], &psu6_equations::SliderMotion, &[f64; 6], &[f64; 10], &[f64; 2]) -> Result<T, PoseError>;
/// The generated `elastic_evaluate`.
pub type ElasticEvaluate = ElasticFunction<ElasticSolution>;
/// The generated `slider_motion`.
pub type SliderMotionOf = fn(&[f64; 6], &[f64; 6], &[f64; 6]) -> Result<psu6_equations::SliderMotion, PoseError>;
/// The generated `elastic_acceleration`.
pub type ElasticAcceleration = ElasticFunction<[f64; 6]>;

/// Each value's bits, for comparisons that must be exact.
pub fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// A rig and its generated code.
pub struct Generated {
    pub rig: Rig,
    pub evaluate: Evaluate,
    pub positions: Positions,
    pub elastic: ElasticEvaluate,
}

impl Generated {
    /// `evaluate` of a motion, load and platform as psu6-model holds them.
    pub fn solve(&self, motion: &Motion, load: &Wrench, platform: &PlatformInertia) -> Result<Solution, PoseError> {
        (self.evaluate)(&motion.q.into(), &motion.qd.into(), &motion.qdd.into(), &load.values(), &platform.values())
    }
}

impl Generated {
    /// `elastic_evaluate` of a state and slider motion as psu6-model holds them.
    pub fn elastic(
        &self,
        state: &State,
        sliders: &SliderMotion,
        load: &Wrench,
        platform: &PlatformInertia,
        spring: &Spring,
    ) -> Result<ElasticSolution, PoseError> {
        (self.elastic)(
            &state.q.into(),
            &state.q_dot.into(),
            &psu6_equations::SliderMotion {
                s: sliders.s.into(),
                s_dot: sliders.s_dot.into(),
                s_ddot: sliders.s_ddot.into(),
            },
            &load.values(),
            &platform.values(),
            &[spring.stiffness, spring.damping],
        )
    }
}

/// The rig this package was built for (PSU6_GEOMETRY, default the wind-tunnel rig).
pub fn built() -> Generated {
    let rig = Rig::from_file(env!("PSU6_BUILT_GEOMETRY")).unwrap();
    Generated {
        rig,
        evaluate: psu6_equations::evaluate,
        positions: psu6_equations::slider_positions,
        elastic: psu6_equations::elastic_evaluate,
    }
}

/// The test rig with tilted rails and chains of different shapes.
pub fn skew() -> Generated {
    let rig = Rig::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/skew_rig.toml")).unwrap();
    Generated {
        rig,
        evaluate: skew_rig::evaluate,
        positions: skew_rig::slider_positions,
        elastic: skew_rig::elastic_evaluate,
    }
}
