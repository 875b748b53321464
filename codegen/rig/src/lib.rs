//! The generated closed-form kinematics and Lagrange dynamics of the rig named by
//! `PSU6_GEOMETRY` at build time (default `model/geometry/wind_tunnel.toml`).
//!
//! Print the code with `cargo run -p psu6-codegen -- --geometry FILE`.

#![allow(
    clippy::excessive_precision,
    clippy::needless_range_loop,
    clippy::neg_cmp_op_on_partial_ord,
    clippy::eq_op,
    clippy::neg_multiply
)]

include!(concat!(env!("OUT_DIR"), "/rig.rs"));
