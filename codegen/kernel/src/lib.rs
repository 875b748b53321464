//! psu6-kernel: the fixed, hand-written part of the generated equations. The generator
//! (psu6-codegen) emits only what follows from a geometry; everything else it calls lives here,
//! where it is linted and tested like any other code: the results and errors of the generated
//! functions, [`Pair`] (two chains computed side by side), the 6×6 solves, the Jacobian's
//! condition number and the angles' [`sin_cos`].

pub mod condition;
mod derivatives;
mod pair;
mod quad;
mod solve;
mod symmetric;
mod trig;

pub use derivatives::{Derivatives, ElasticDerivatives, ElasticPartials};
pub use pair::Pair;
#[cfg(target_arch = "x86_64")]
pub use quad::AvxQuad;
pub use quad::{PairOfPairs, Quad};
pub use solve::{solve_transposed, Real};
pub use symmetric::{solve_symmetric, SymmetricFactor};
pub use trig::sin_cos;

/// Whether this CPU and its OS run AVX: the generated hot functions then take their AVX build
/// (the standard library caches the answer).
#[inline]
pub fn avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::arch::is_x86_feature_detected!("avx");
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

/// `pub fn name(..) body` built twice, for the baseline (`name_sse2`) and with AVX (`name_avx`),
/// chosen at run time like the generated hot functions: the same operations in the same order
/// (no FMA), so the same bits either way, in fewer instructions. `name_baseline` is the body,
/// for a test to compare the builds.
macro_rules! avx_dispatched {
    ($(#[$attribute:meta])* pub fn $name:ident / $baseline:ident, $sse2:ident, $avx:ident
        ($($argument:ident: $type:ty),*) $(-> $output:ty)? $body:block) => {
        $(#[$attribute])*
        #[inline]
        pub fn $name($($argument: $type),*) $(-> $output)? {
            #[cfg(target_arch = "x86_64")]
            if $crate::avx() {
                // SAFETY: the CPU has AVX.
                return unsafe { $avx($($argument),*) };
            }
            $sse2($($argument),*)
        }

        #[inline(always)]
        fn $baseline($($argument: $type),*) $(-> $output)? $body

        #[inline(never)]
        fn $sse2($($argument: $type),*) $(-> $output)? {
            $baseline($($argument),*)
        }

        // Out of line also in a caller built with AVX (a generated function), whose own values
        // would compete with its registers.
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx")]
        #[inline(never)]
        unsafe fn $avx($($argument: $type),*) $(-> $output)? {
            $baseline($($argument),*)
        }
    };
}
pub(crate) use avx_dispatched;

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
    /// A strut of the elastic model has (nearly) zero length.
    CollapsedStrut {
        chain: u8,
    },
    /// The elastic model's mass matrix is not positive definite.
    SingularMassMatrix,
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
            PoseError::CollapsedStrut { chain } => {
                write!(f, "chain {chain}: the elastic strut has collapsed to zero length")
            }
            PoseError::SingularMassMatrix => write!(f, "the elastic model's mass matrix is not positive definite"),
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
    /// |det J|, from the pivots of the solve for the forces.
    pub determinant: f64,
    pub forces: [f64; 6],
}

/// What the rigid `evaluate` computes before its solve: the slider motion, J and the
/// generalized forces Q.
pub type Terms = (SliderMotion, [[f64; 6]; 6], [f64; 6]);

/// A [`Solution`] and J⁻ᵀ from its solve's elimination, None where the inverse overflows.
pub type SolutionWithInverse = (Solution, Option<[[f64; 6]; 6]>);

impl Solution {
    /// The forces from Jᵀ·F = Q, with the motion and J they come with; Err if J is singular.
    #[inline(always)]
    pub fn solve((slider_motion, jacobian, generalized_force): Terms) -> Result<Solution, PoseError> {
        let Some((forces, determinant)) = solve_transposed(&jacobian, &generalized_force) else {
            return Err(PoseError::SingularJacobian);
        };
        let SliderMotion { s, s_dot, s_ddot } = slider_motion;
        Ok(Solution { s, s_dot, s_ddot, jacobian, determinant, forces })
    }

    /// [`Solution::solve`] and J⁻ᵀ from one elimination, each with the bits it has alone: the
    /// condition number's inverse for little more than the solve. The inverse is None where
    /// it overflows.
    #[inline(always)]
    pub fn solve_with_inverse(
        (slider_motion, jacobian, generalized_force): Terms,
    ) -> Result<SolutionWithInverse, PoseError> {
        let Some((forces, determinant, inverse)) = solve::solve_and_inverse_transposed(&jacobian, &generalized_force)
        else {
            return Err(PoseError::SingularJacobian);
        };
        let SliderMotion { s, s_dot, s_ddot } = slider_motion;
        Ok((Solution { s, s_dot, s_ddot, jacobian, determinant, forces }, inverse))
    }
}

/// Everything the elastic `elastic_evaluate` computes at a state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticSolution {
    /// The actual pose's acceleration.
    pub q_ddot: [f64; 6],
    /// On slider i+1 along its rail direction (N).
    pub forces: [f64; 6],
    /// Strut tensions k·(l − l0) + c·l̇ (N).
    pub tensions: [f64; 6],
    /// The mass matrix in q, upper triangle (`[j][k]`, j ≤ k) and mirrored.
    pub mass_matrix: [[f64; 6]; 6],
}

/// Uniform numbers in [0, 1) by xorshift from a nonzero `seed`, for the tests (no dependency).
#[cfg(test)]
fn uniform_from(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}
