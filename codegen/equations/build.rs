//! Generates the rig's code into OUT_DIR: `rig.rs` from PSU6_GEOMETRY (default: the wind-tunnel
//! rig); for the tests, which compile them beside it, `skew_rig.rs` from the test geometry and
//! `*_one_lane.rs`, the same two rigs without paired chains.

use std::path::{Path, PathBuf};

fn generate(geometry: &Path, out: &Path, options: psu6_codegen::Options) {
    println!("cargo:rerun-if-changed={}", geometry.display());
    let rig = psu6_model::Rig::from_file(geometry).unwrap_or_else(|error| {
        // A build script reports through its exit status; the message is the geometry error.
        eprintln!("error: {error}");
        std::process::exit(1)
    });
    // The file's name, not its path: the generated code is the same from any checkout.
    let name = geometry.file_name().map_or_else(|| geometry.display().to_string(), |n| n.to_string_lossy().into());
    let generated = psu6_codegen::generate_with(&rig, &name, options);
    std::fs::write(out, generated.code).expect("OUT_DIR is writable");
}

fn main() {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap());
    println!("cargo:rerun-if-env-changed=PSU6_GEOMETRY");
    let geometry = match std::env::var_os("PSU6_GEOMETRY") {
        Some(path) => PathBuf::from(path),
        None => manifest.join("../../model/geometry/wind_tunnel.toml"),
    };
    let geometry = geometry.canonicalize().unwrap_or(geometry);
    // For this package's tests and benchmarks only (the library never reads it).
    println!("cargo:rustc-env=PSU6_BUILT_GEOMETRY={}", geometry.display());
    let (paired, one_lane) = (psu6_codegen::Options::default(), psu6_codegen::Options { pair_chains: false });
    generate(&geometry, &out.join("rig.rs"), paired);
    generate(&geometry, &out.join("rig_one_lane.rs"), one_lane);
    let skew = manifest.join("tests/skew_rig.toml");
    generate(&skew, &out.join("skew_rig.rs"), paired);
    generate(&skew, &out.join("skew_rig_one_lane.rs"), one_lane);
}
