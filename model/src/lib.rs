//! The numeric 6-PSU model: geometry file, inverse position, influence-coefficient
//! Jacobian and a Newton–Euler / virtual-work inverse dynamics.
//!
//! This crate is the reference that the generated Lagrange code is checked against, so it
//! deliberately shares no formulas with `psu6-codegen` beyond the conventions below.
//!
//! Conventions: pose `q = (x, y, z, roll α, pitch β, yaw γ)`; `O0 = home + (x, y, z)` in base
//! axes; `R = Rz(γ)·Ry(β)·Rx(α)` (fixed axes X, then Y, then Z); `q̇`, `q̈` are plain time
//! derivatives of these six numbers (Euler-angle rates, not body rates).

pub mod dynamics;
pub mod elastic;
pub mod geometry;
pub mod kinematics;
pub mod mobility;
pub mod motion;
pub mod sample;
pub mod signals;

pub use dynamics::{Energies, Wrench};
pub use geometry::{Chain, GeometryError, Payload, PlatformInertia, Rig, Strut, StrutElasticity};
pub use kinematics::{KinematicsError, Motion, RigKinematics};

/// A 128-bit fingerprint of the rig's numbers and the generator's version: equal fingerprints,
/// equal generated code (the FMUs' GUID and instantiation token). FNV-1a over the rig's exact
/// `Debug` text: no dependency for a few lines.
pub fn fingerprint(rig: &Rig) -> u128 {
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013B;
    let text = format!("psu6-codegen {} {:?}", env!("CARGO_PKG_VERSION"), rig);
    text.bytes()
        .fold(0x6C62_272E_07BB_0142_62B8_2175_6295_C58D, |hash, byte| (hash ^ u128::from(byte)).wrapping_mul(PRIME))
}

/// A time for messages: seconds rounded to the microsecond, without trailing zeros (`0.072 s`).
pub fn display_time(t: f64) -> String {
    let text = format!("{t:.6}");
    let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.') } else { &text };
    format!("{text} s")
}
