//! Shared by the CLI's tests.

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

/// `target/fmu/<name>` of the workspace if it has been built. A test without it skips, saying
/// so, unless `PSU6_REQUIRE_FMUS` is set (as `tests/run.sh` sets it), where it fails. Only
/// the importer tests read the FMUs.
#[cfg_attr(not(feature = "importer"), allow(dead_code))]
pub fn built_fmu(name: &str) -> Option<PathBuf> {
    let path = root().join("target/fmu").join(name);
    if path.exists() {
        return Some(path);
    }
    let reason = format!("{} is missing: build the FMUs first (bash tests/run.sh)", path.display());
    assert!(std::env::var_os("PSU6_REQUIRE_FMUS").is_none(), "{reason}");
    eprintln!("skipped: {reason}");
    None
}
