//! The generated closed-form kinematics and Lagrange dynamics of the rig named by
//! `PSU6_GEOMETRY` at build time (default `model/geometry/wind_tunnel.toml`).
//!
//! Print the code with `cargo run -p psu6-codegen -- --geometry FILE`.

/// Compiles the generated file `$file` of this package's OUT_DIR as module `$module`, allowing
/// the lints straight-line generated code trips: long literals, the `sum − sum` finiteness
/// probe, `-1.0 * x` where a lane constant is −1, unused items of a rig's test copy.
#[macro_export]
#[doc(hidden)]
macro_rules! generated_module {
    ($module:ident, $file:literal) => {
        #[allow(
            clippy::excessive_precision,
            clippy::needless_range_loop,
            clippy::neg_cmp_op_on_partial_ord,
            clippy::eq_op,
            clippy::neg_multiply,
            dead_code
        )]
        mod $module {
            include!(concat!(env!("OUT_DIR"), "/", $file));
        }
    };
}

generated_module!(rig, "rig.rs");
pub use rig::*;
