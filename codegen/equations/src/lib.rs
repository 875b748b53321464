//! The closed-form kinematics and Lagrange dynamics of the rig named by `PSU6_GEOMETRY` at
//! build time (default `model/geometry/wind_tunnel.toml`): generated code over the hand-written
//! [`kernel`].
//!
//! Print the code with `cargo run -p psu6-codegen -- --geometry FILE`.

pub use psu6_kernel as kernel;
pub use psu6_kernel::{
    Derivatives, ElasticDerivatives, ElasticSolution, PoseError, SliderMotion, Solution, SolutionWithInverse,
};

/// Compiles the generated file `$file` of this package's OUT_DIR as module `$module` over the
/// kernel, allowing the lints straight-line generated code trips: long literals, the
/// `sum − sum` finiteness probe, `-1.0 * x` where a lane constant is −1, signal names such as
/// `load_Fx` as identifiers, the kernel items a rig without pairs does not use.
#[macro_export]
#[doc(hidden)]
macro_rules! generated_module {
    ($vis:vis $module:ident, $file:literal) => {
        #[allow(
            clippy::excessive_precision,
            clippy::neg_cmp_op_on_partial_ord,
            clippy::eq_op,
            clippy::neg_multiply,
            non_snake_case,
            unused_imports,
            dead_code
        )]
        $vis mod $module {
            use $crate::kernel::{
                avx, sin_cos, solve_symmetric, Derivatives, ElasticDerivatives, ElasticPartials, ElasticSolution, Pair, PairOfPairs,
                PoseError, Quad, SliderMotion, Solution, SolutionWithInverse,
            };
            #[cfg(target_arch = "x86_64")]
            use $crate::kernel::AvxQuad;
            include!(concat!(env!("OUT_DIR"), "/", $file));
        }
    };
}

generated_module!(rig, "rig.rs");
pub use rig::*;
