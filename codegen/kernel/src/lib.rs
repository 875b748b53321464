//! psu6-kernel: the fixed, hand-written part of the generated equations. The generator
//! (psu6-codegen) emits only what follows from a geometry; everything else it calls lives here,
//! where it is linted and tested like any other code: the results and errors of the generated
//! functions, [`Pair`] (two chains computed side by side) and the 6×6 solve.

mod pair;
mod solve;

pub use pair::Pair;
pub use solve::{solve_transposed, Real};

/// Why a state has no valid result; chains are 1-based.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PoseError {
    /// `variable` is the input's signal name (`pitch_dot`, `platform_Ixz`).
    NonFinite {
        variable: &'static str,
    },
    Unreachable {
        chain: u8,
    },
    Singular {
        chain: u8,
    },
    SingularJacobian,
}

impl core::fmt::Display for PoseError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PoseError::NonFinite { variable } => write!(f, "input `{variable}` is not finite"),
            PoseError::Unreachable { chain } => {
                write!(f, "chain {chain}: unreachable, the strut cannot reach its rail")
            }
            PoseError::Singular { chain } => {
                write!(f, "chain {chain}: strut perpendicular to its rail, the Jacobian is singular")
            }
            PoseError::SingularJacobian => write!(f, "the Jacobian is singular (parallel singularity)"),
        }
    }
}

impl std::error::Error for PoseError {}

/// Slider positions (m), velocities (m/s) and accelerations (m/s²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SliderMotion {
    pub s: [f64; 6],
    pub s_dot: [f64; 6],
    pub s_ddot: [f64; 6],
}

/// Everything the rigid `evaluate` computes; `forces[i]` acts on slider i+1 along its rail
/// direction (N).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    pub s: [f64; 6],
    pub s_dot: [f64; 6],
    pub s_ddot: [f64; 6],
    pub jacobian: [[f64; 6]; 6],
    pub forces: [f64; 6],
}
