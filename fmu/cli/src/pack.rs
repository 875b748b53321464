//! `psu6 fmu`: builds the FMU library for a geometry (cargo, with `PSU6_GEOMETRY`) and writes
//! `<name>.fmu` (FMI 2.0) and `<name>_fmi3.fmu` (FMI 3.0), each co-simulation + model
//! exchange, and `<name>.ssp`: the FMI 2.0 FMUs with one parameter set per payload.

use std::fmt;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use psu6_fmu_package::description::{self, fmi2, fmi3};
use psu6_fmu_package::documentation;
use psu6_fmu_package::ssp;
use psu6_fmu_package::variables::Model;
use psu6_model::{GeometryError, Payload, Rig};

/// Why packaging failed.
#[derive(Debug)]
pub enum PackError {
    Geometry(GeometryError),
    /// Payloads that cannot be parameter sets side by side.
    Payloads(String),
    Build(String),
    Io(PathBuf, std::io::Error),
}

impl fmt::Display for PackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PackError::Geometry(e) => write!(f, "{e}"),
            PackError::Payloads(message) => write!(f, "{message}"),
            PackError::Build(message) => write!(f, "building the FMU library failed: {message}"),
            PackError::Io(path, e) => write!(f, "{}: {e}", path.display()),
        }
    }
}

impl std::error::Error for PackError {}

/// The psu6 source tree that FMUs are built in: `given` (`--workspace` or `PSU6_WORKSPACE`), else
/// the nearest folder at or above the current one that holds it.
pub fn find_workspace(given: Option<&Path>) -> Result<PathBuf, String> {
    let is_workspace =
        |dir: &Path| dir.join("Cargo.toml").is_file() && dir.join("codegen/equations/Cargo.toml").is_file();
    if let Some(dir) = given {
        return match dir.canonicalize() {
            Ok(dir) if is_workspace(&dir) => Ok(dir),
            _ => Err(format!("{} is not a psu6 source tree (no codegen/equations/Cargo.toml)", dir.display())),
        };
    }
    let here = std::env::current_dir().map_err(|e| format!("the current folder: {e}"))?;
    here.ancestors().find(|dir| is_workspace(dir)).map(Path::to_path_buf).ok_or_else(|| {
        format!(
            "building needs the psu6 source tree, and neither {} nor a folder above it is one: \
             run psu6 inside a checkout, or pass --workspace DIR (or set PSU6_WORKSPACE)",
            here.display()
        )
    })
}

/// Paths of the FMUs written, and what they need to load.
#[derive(Debug, Clone)]
pub struct Fmus {
    pub fmi2: PathBuf,
    pub fmi3: PathBuf,
    /// The elastic-strut FMUs (FMI 2, FMI 3), for a geometry with strut elasticity.
    pub elastic: Option<(PathBuf, PathBuf)>,
    /// The SSP package, and its parameter sets' names (the default first).
    pub ssp: (PathBuf, Vec<String>),
    pub requirement: String,
}

/// Everything that describes the rig's `model` to an importer.
pub fn describe(rig: &Rig, model: Model) -> description::Rig {
    let fingerprint = psu6_model::fingerprint(rig);
    let platform = rig.platform.values();
    let (name, guid, parameter_starts, what) = match model {
        Model::Rigid => (
            rig.name.clone(),
            psu6_fmu_package::facts::guid(fingerprint),
            [&platform[..], &[psu6_model::kinematics::DEFAULT_MAX_JACOBIAN_CONDITION]].concat(),
            "slider positions and driving forces from the platform pose, by generated closed-form Lagrange equations",
        ),
        Model::Elastic => {
            let spring = psu6_model::elastic::Spring::of(rig)
                .unwrap_or(psu6_model::elastic::Spring { stiffness: 0.0, damping: 0.0 });
            (
                format!("{}_elastic", rig.name),
                psu6_fmu_package::facts::elastic_guid(fingerprint),
                [&platform[..], &[spring.stiffness, spring.damping, psu6_fmu_package::facts::DEFAULT_INTEGRATOR_TOLERANCE]].concat(),
                "elastic struts: slider forces, pose error, strut tensions and natural frequencies from the commanded pose, by generated closed-form Lagrange equations",
            )
        }
    };
    let (rigid, elastic) = psu6_codegen::structure::of(rig);
    let dependencies = match model {
        Model::Rigid => rigid,
        Model::Elastic => elastic.unwrap_or_default(),
    };
    description::Rig {
        name,
        model,
        dependencies,
        guid,
        parameter_starts,
        description: format!("6-PSU wind-tunnel manipulator {}: {what}", rig.name),
        generation_tool: format!("psu6 {}", env!("CARGO_PKG_VERSION")),
        // Only a time that does not change the bytes of a rebuild (reproducible-builds.org).
        generation_date_and_time: std::env::var("SOURCE_DATE_EPOCH")
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .map(psu6_fmu_package::description::date_and_time),
    }
}

fn vector(v: &nalgebra::Vector3<f64>) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

/// The rig's numbers for the documentation page.
pub fn geometry_rows(rig: &Rig) -> Vec<(String, String)> {
    let mut rows = vec![
        ("gravity (m/s²)".to_string(), vector(&rig.gravity)),
        ("home O0 (m)".to_string(), vector(&rig.home)),
        ("platform mass (kg)".to_string(), format!("{:?}", rig.platform.mass)),
        ("platform CoM (m, platform axes)".to_string(), vector(&rig.platform.com)),
        (
            "platform inertia about CoM (kg m²)".to_string(),
            format!("{:?}", rig.platform.inertia.transpose().as_slice()),
        ),
        ("slider mass (kg)".to_string(), format!("{:?}", rig.slider_mass)),
        ("strut length (m)".to_string(), format!("{:?}", rig.strut.length)),
        ("strut mass (kg)".to_string(), format!("{:?}", rig.strut.mass)),
        ("strut CoM fraction from B".to_string(), format!("{:?}", rig.strut.com_fraction)),
        ("strut transverse inertia (kg m²)".to_string(), format!("{:?}", rig.strut.transverse_inertia)),
    ];
    for (k, chain) in rig.chains.iter().enumerate() {
        let stroke = chain.stroke.map_or_else(|| "none".to_string(), |[a, b]| format!("[{a:?}, {b:?}]"));
        rows.push((
            format!("chain {}", k + 1),
            format!(
                "rail point {}, direction {}, joint {}, branch {:+}, stroke {stroke}",
                vector(&chain.rail_point),
                vector(&chain.rail_direction),
                vector(&chain.joint),
                chain.branch
            ),
        ));
    }
    rows
}

/// `cargo build --release` in `workspace` of the code generated for `geometry` (canonical).
pub fn cargo_build(workspace: &Path, geometry: &Path) -> Command {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut command = Command::new(cargo);
    command.args(["build", "--release"]);
    for_rig(&mut command, workspace, geometry);
    command
}

/// Runs `command` in `workspace` for the rig of `geometry`.
fn for_rig(command: &mut Command, workspace: &Path, geometry: &Path) {
    command.current_dir(workspace);
    // The default rig needs no variable: leaving it unset keeps cargo from rebuilding the
    // generated crate each time this and a plain `cargo build` alternate.
    let default = workspace.join(psu6_model::geometry::DEFAULT_GEOMETRY_PATH);
    if default.canonicalize().ok().as_deref() == Some(geometry) {
        command.env_remove("PSU6_GEOMETRY");
    } else {
        command.env("PSU6_GEOMETRY", geometry);
    }
}

/// The platform the FMU binaries are for (the only one built here).
const TARGET: &str = "x86_64-unknown-linux-gnu";
/// The oldest glibc the portable binaries load on (manylinux2014: RHEL 7, Ubuntu 14.04 and later).
pub const PORTABLE_GLIBC: &str = "2.17";

/// How the FMU library is linked.
#[derive(Clone, Debug, PartialEq)]
pub enum Linker {
    /// cargo-zigbuild and zig, against glibc [`PORTABLE_GLIBC`]: loads on old Linux too.
    Zig { zigbuild: PathBuf },
    /// The machine's own linker and glibc.
    Native,
}

impl Linker {
    /// cargo-zigbuild from the workspace's `.venv` or PATH, if zig is there too (on PATH, or
    /// the `ziglang` package beside it); else [`Linker::Native`].
    pub fn find(workspace: &Path) -> Linker {
        let path = std::env::var_os("PATH").unwrap_or_default();
        let folders = std::iter::once(workspace.join(".venv/bin")).chain(std::env::split_paths(&path));
        let zig_on_path = std::env::split_paths(&path).any(|dir| dir.join("zig").is_file());
        for folder in folders {
            let zigbuild = folder.join("cargo-zigbuild");
            if zigbuild.is_file() && (zig_on_path || has_ziglang(&folder)) {
                return Linker::Zig { zigbuild };
            }
        }
        Linker::Native
    }

    /// `cargo build --release` for the FMU's target, through this linker.
    fn command(&self) -> Command {
        match self {
            Linker::Zig { zigbuild } => {
                let mut command = Command::new(zigbuild);
                // zig may come from the `ziglang` package of the Python beside cargo-zigbuild.
                let folder = zigbuild.parent().expect("a file in a folder");
                let path = std::env::var_os("PATH").unwrap_or_default();
                let paths = std::iter::once(folder.to_path_buf()).chain(std::env::split_paths(&path));
                command.env("PATH", std::env::join_paths(paths).expect("PATH entries"));
                command.args(["zigbuild", "--release", "--target", &format!("{TARGET}.{PORTABLE_GLIBC}")]);
                command
            }
            Linker::Native => {
                let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
                let mut command = Command::new(cargo);
                command.args(["build", "--release", "--target", TARGET]);
                command
            }
        }
    }

    /// What the built FMUs need of the machine that loads them.
    pub fn requirement(&self) -> String {
        match self {
            Linker::Zig { .. } => format!("glibc {PORTABLE_GLIBC} or later"),
            Linker::Native => {
                let glibc = Command::new("getconf")
                    .arg("GNU_LIBC_VERSION")
                    .output()
                    .ok()
                    .and_then(|o| String::from_utf8(o.stdout).ok())
                    .map_or_else(|| "this machine's glibc".to_string(), |v| v.trim().to_string());
                format!(
                    "up to {glibc}, this machine's: they may not load on older Linux. For FMUs that load on glibc \
                     {PORTABLE_GLIBC} and later, install zig and cargo-zigbuild (`pip install ziglang cargo-zigbuild`, \
                     or `bash tests/run.sh`, which puts them in .venv) and run psu6 fmu again"
                )
            }
        }
    }
}

/// Whether the virtual environment whose `bin` is `folder` has the `ziglang` package.
fn has_ziglang(folder: &Path) -> bool {
    let lib = folder.with_file_name("lib");
    std::fs::read_dir(lib)
        .into_iter()
        .flatten()
        .flatten()
        .any(|python| python.path().join("site-packages/ziglang").is_dir())
}

/// Flags that keep the build's own folders out of the binary, so that the same geometry gives
/// the same FMU from any checkout (no `trim-paths` on stable cargo yet).
fn remapped_paths(workspace: &Path) -> String {
    let cargo_home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|home| Path::new(&home).join(".cargo")));
    let mut flags = vec!["--remap-path-prefix".to_string(), format!("{}=psu6", workspace.display())];
    if let Some(home) = cargo_home {
        flags.extend(["--remap-path-prefix".to_string(), format!("{}=cargo", home.display())]);
    }
    flags.join("\u{1f}")
}

/// Builds the library for `geometry` (canonical) with cargo (progress on stderr) and returns its path.
pub fn build_library(workspace: &Path, geometry: &Path, linker: &Linker) -> Result<PathBuf, PackError> {
    let mut command = linker.command();
    for_rig(&mut command, workspace, geometry);
    command.env("CARGO_ENCODED_RUSTFLAGS", remapped_paths(workspace));
    command.args(["-p", "psu6-fmu", "--lib", "--message-format=json-render-diagnostics"]);
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| PackError::Build(format!("cannot run cargo: {e}")))?;
    let mut library = None;
    for line in BufReader::new(child.stdout.take().expect("piped")).lines() {
        let line = line.map_err(|e| PackError::Build(e.to_string()))?;
        let Ok(message) = serde_json::from_str::<serde_json::Value>(&line) else { continue };
        if message["reason"] == "compiler-artifact" && message["target"]["name"] == "psu6_fmu" {
            let files = message["filenames"].as_array().cloned().unwrap_or_default();
            library = files.iter().filter_map(|f| f.as_str()).find(|f| f.ends_with(".so")).map(PathBuf::from);
        }
    }
    let status = child.wait().map_err(|e| PackError::Build(e.to_string()))?;
    if !status.success() {
        return Err(PackError::Build(format!("cargo exited with {status} (the messages above say why)")));
    }
    library.ok_or_else(|| PackError::Build("cargo built no psu6_fmu shared library".into()))
}

/// A zip archive (an FMU or an SSP) of `entries`.
fn write_fmu(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), PackError> {
    let io = |e: std::io::Error| PackError::Io(path.to_path_buf(), e);
    let file = std::fs::File::create(path).map_err(io)?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| io(e.into()))?;
        zip.write_all(bytes).map_err(io)?;
    }
    zip.finish().map_err(|e| io(e.into()))?;
    Ok(())
}

/// The SSP parameter sets: the rig's own payload (named after the rig, the default), then
/// `payloads`; their names must differ, since each is a file and an SSD variant.
pub fn parameter_sets(rig: &Rig, payloads: &[(PathBuf, Payload)]) -> Result<Vec<ssp::ParameterSet>, PackError> {
    let mut sets = vec![ssp::ParameterSet { name: rig.name.clone(), platform: rig.platform.values() }];
    for (path, payload) in payloads {
        // Each set but the rig's own is also a variant `<name>.ssd`: not the package's own two.
        let taken = [ssp::DEFAULT_VARIANT, ssp::SUBSYSTEM_VARIANT].map(|variant| variant.trim_end_matches(".ssd"));
        if taken.contains(&payload.name.as_str()) {
            return Err(PackError::Payloads(format!(
                "{}: the payload name {:?} is that of the package's own variant {}.ssd: choose another `name`",
                path.display(),
                payload.name,
                payload.name
            )));
        }
        if let Some(same) = sets.iter().position(|s| s.name == payload.name) {
            let other = if same == 0 {
                "the rig's own payload".to_string()
            } else {
                payloads[same - 1].0.display().to_string()
            };
            return Err(PackError::Payloads(format!(
                "{}: payload name {:?} is also {other}'s: each parameter set needs its own `name`",
                path.display(),
                payload.name
            )));
        }
        sets.push(ssp::ParameterSet { name: payload.name.clone(), platform: payload.platform.values() });
    }
    Ok(sets)
}

/// Validates the geometry, builds the library in `workspace` and writes both FMUs into `out`,
/// then the SSP package with a parameter set for the rig's payload and each of `payloads`.
pub fn build_fmus(
    workspace: &Path,
    geometry: &Path,
    out: &Path,
    payloads: &[(PathBuf, Payload)],
) -> Result<Fmus, PackError> {
    let rig = Rig::from_file(geometry).map_err(PackError::Geometry)?;
    let sets = parameter_sets(&rig, payloads)?;
    let geometry = geometry.canonicalize().map_err(|e| PackError::Io(geometry.to_path_buf(), e))?;
    let linker = Linker::find(workspace);
    let library = build_library(workspace, &geometry, &linker)?;
    let binary = std::fs::read(&library).map_err(|e| PackError::Io(library.clone(), e))?;
    std::fs::create_dir_all(out).map_err(|e| PackError::Io(out.to_path_buf(), e))?;
    // One library serves both models: the token an importer instantiates with chooses.
    let write_pair = |model: Model| -> Result<(PathBuf, PathBuf), PackError> {
        let described = describe(&rig, model);
        let page = documentation::index_html(&described, &geometry_rows(&rig)).into_bytes();
        let name = &described.name;
        let paths = (out.join(format!("{name}.fmu")), out.join(format!("{name}_fmi3.fmu")));
        write_fmu(
            &paths.0,
            &[
                ("modelDescription.xml".into(), fmi2::xml(&described).into_bytes()),
                (format!("binaries/linux64/{name}.so"), binary.clone()),
                ("documentation/index.html".into(), page.clone()),
            ],
        )?;
        write_fmu(
            &paths.1,
            &[
                ("modelDescription.xml".into(), fmi3::xml(&described).into_bytes()),
                (format!("binaries/x86_64-linux/{name}.so"), binary.clone()),
                ("documentation/index.html".into(), page),
            ],
        )?;
        Ok(paths)
    };
    let (fmi2, fmi3) = write_pair(Model::Rigid)?;
    let elastic = match rig.strut.elasticity {
        Some(_) => Some(write_pair(Model::Elastic)?),
        None => None,
    };
    let ssp = write_ssp(&rig, out, &fmi2, elastic.as_ref().map(|(fmi2, _)| fmi2.as_path()), &sets)?;
    Ok(Fmus {
        fmi2,
        fmi3,
        elastic,
        ssp: (ssp, sets.into_iter().map(|s| s.name).collect()),
        requirement: linker.requirement(),
    })
}

/// `<rig>.ssp` in `out`: the FMI 2 FMUs written (components `rig` and `elastic`) and `sets`.
fn write_ssp(
    rig: &Rig,
    out: &Path,
    rigid: &Path,
    elastic: Option<&Path>,
    sets: &[ssp::ParameterSet],
) -> Result<PathBuf, PackError> {
    let mut components = vec![(ssp::Component { name: "rig".into(), fmu: String::new(), model: Model::Rigid }, rigid)];
    if let Some(path) = elastic {
        components.push((ssp::Component { name: "elastic".into(), fmu: String::new(), model: Model::Elastic }, path));
    }
    let mut entries = Vec::new();
    for (component, path) in &mut components {
        let file = path.file_name().expect("an FMU file").to_string_lossy().into_owned();
        entries.push((
            format!("resources/{file}"),
            std::fs::read(&path).map_err(|e| PackError::Io(path.to_path_buf(), e))?,
        ));
        component.fmu = file;
    }
    let components: Vec<ssp::Component> = components.into_iter().map(|(c, _)| c).collect();
    let mut all = ssp::entries(&rig.name, &components, sets);
    all.extend(entries);
    let path = out.join(format!("{}.ssp", rig.name));
    write_fmu(&path, &all)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zig_is_found_in_the_workspace_venv() {
        let workspace = tempfile::tempdir().unwrap();
        let bin = workspace.path().join(".venv/bin");
        std::fs::create_dir_all(&bin).unwrap();
        std::fs::write(bin.join("cargo-zigbuild"), "").unwrap();
        // cargo-zigbuild alone is not enough: zig must be there too (here, the ziglang package).
        let without_zig = Linker::find(workspace.path());
        assert!(
            without_zig == Linker::Native
                || !matches!(&without_zig, Linker::Zig { zigbuild } if zigbuild.starts_with(workspace.path()))
        );
        std::fs::create_dir_all(workspace.path().join(".venv/lib/python3.11/site-packages/ziglang")).unwrap();
        assert_eq!(Linker::find(workspace.path()), Linker::Zig { zigbuild: bin.join("cargo-zigbuild") });
        assert_eq!(Linker::find(workspace.path()).requirement(), "glibc 2.17 or later");
    }

    #[test]
    fn a_native_build_says_how_to_get_portable_fmus() {
        let requirement = Linker::Native.requirement();
        assert!(requirement.contains("pip install ziglang cargo-zigbuild"), "{requirement}");
        assert!(requirement.contains("glibc 2.17"), "{requirement}");
    }
}
