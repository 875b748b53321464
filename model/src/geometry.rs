//! The rig's geometry file (TOML): schema, loading and validation.
//!
//! The schema is a user interface (the build, the CLI and the tests read it), so its keys are
//! fixed and unknown keys are rejected. Every validation failure names the file, the key and,
//! where it applies, the 1-based chain.

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use serde::Deserialize;

use crate::kinematics::{self, ChainPosition};

/// The largest magnitude of any number in a geometry or platform (SI units). Far beyond any
/// wind-tunnel rig, and small enough that the dynamics (products of up to four such numbers)
/// cannot overflow.
pub const MAX_MAGNITUDE: f64 = 1e6;

/// The stiffest strut accepted (N/m): far beyond steel struts of any rig's size, and small
/// enough that k times a pose error in metres stays a usable force.
pub const MAX_STIFFNESS: f64 = 1e12;

/// The longest rig name: it names files and the FMU's C model identifier.
pub const MAX_NAME_LENGTH: usize = 64;

/// Finite and within [`MAX_MAGNITUDE`].
fn usable(value: f64) -> bool {
    value.abs() <= MAX_MAGNITUDE
}

/// How far slider position `s` lies outside `stroke` (m); zero or negative inside it.
pub fn stroke_excess([low, high]: [f64; 2], s: f64) -> f64 {
    (low - s).max(s - high)
}

/// Strut-to-rail angles closer than this to perpendicular make the Jacobian near-singular.
pub const MIN_STRUT_RAIL_ANGLE_DEG: f64 = 5.0;

/// The platform with the aircraft model: one rigid body. Replaceable at run time.
#[derive(Clone, Debug, PartialEq)]
pub struct PlatformInertia {
    /// kg
    pub mass: f64,
    /// CoM from O0, platform axes, m
    pub com: Vector3<f64>,
    /// About the CoM, platform axes, kg m²
    pub inertia: Matrix3<f64>,
}

/// The six identical struts.
#[derive(Clone, Debug, PartialEq)]
pub struct Strut {
    pub length: f64,
    pub mass: f64,
    /// CoM at `com_fraction * length` from B toward U.
    pub com_fraction: f64,
    /// About the CoM, perpendicular to the axis (no axial inertia: slender strut).
    pub transverse_inertia: f64,
    /// Axial elasticity, for the elastic-strut model; None for a rigid-only rig.
    pub elasticity: Option<StrutElasticity>,
}

/// A strut's axial spring and damper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrutElasticity {
    /// Pa
    pub youngs_modulus: f64,
    /// m²
    pub section_area: f64,
    /// N·s/m
    pub axial_damping: f64,
}

impl Strut {
    /// Axial stiffness k = E·A/l0 (N/m), if the strut has elasticity.
    pub fn stiffness(&self) -> Option<f64> {
        self.elasticity.map(|e| e.youngs_modulus * e.section_area / self.length)
    }
}

/// One P-S-U chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// A point of the rail line, base axes; s = 0 there.
    pub rail_point: Vector3<f64>,
    /// Unit vector along the rail, base axes.
    pub rail_direction: Vector3<f64>,
    /// Universal joint U in platform axes.
    pub joint: Vector3<f64>,
    /// +1 or −1: the sign of the root in the inverse position.
    pub branch: f64,
    /// Travel limits of s, if given.
    pub stroke: Option<[f64; 2]>,
}

/// A validated rig.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    pub name: String,
    pub gravity: Vector3<f64>,
    /// O0 in base axes at the zero pose.
    pub home: Vector3<f64>,
    pub platform: PlatformInertia,
    pub slider_mass: f64,
    pub strut: Strut,
    pub chains: [Chain; 6],
}

/// A geometry file that cannot be used, with where the problem is.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryError {
    pub file: PathBuf,
    /// The TOML key, dotted (`strut.length`), or empty for a syntax error.
    pub key: String,
    /// 1-based chain number, where the problem belongs to one chain.
    pub chain: Option<usize>,
    pub message: String,
}

impl fmt::Display for GeometryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.file.display())?;
        if let Some(chain) = self.chain {
            write!(f, "chain {chain}: ")?;
        }
        if !self.key.is_empty() {
            write!(f, "`{}`: ", self.key)?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for GeometryError {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometryFile {
    name: String,
    gravity: [f64; 3],
    home: HomeTable,
    platform: PlatformTable,
    slider: SliderTable,
    strut: StrutTable,
    chain: Vec<ChainTable>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct HomeTable {
    position: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PlatformTable {
    mass: f64,
    com: [f64; 3],
    inertia: [[f64; 3]; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SliderTable {
    mass: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StrutTable {
    length: f64,
    mass: f64,
    com_fraction: Option<f64>,
    transverse_inertia: Option<f64>,
    youngs_modulus: Option<f64>,
    section_area: Option<f64>,
    axial_damping: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ChainTable {
    rail_point: [f64; 3],
    rail_direction: Option<[f64; 3]>,
    joint: [f64; 3],
    branch: i64,
    stroke: Option<[f64; 2]>,
}

/// Collects the context (file, chain) so that each check is one line.
struct Checker<'a> {
    file: &'a Path,
    chain: Option<usize>,
}

impl Checker<'_> {
    fn error(&self, key: &str, message: impl Into<String>) -> GeometryError {
        GeometryError {
            file: self.file.to_path_buf(),
            key: key.to_string(),
            chain: self.chain,
            message: message.into(),
        }
    }

    /// Finite and within [`MAX_MAGNITUDE`].
    fn finite(&self, key: &str, values: &[f64]) -> Result<(), GeometryError> {
        match values.iter().find(|v| !usable(**v)) {
            Some(v) if v.is_finite() => {
                Err(self.error(key, format!("must be at most {MAX_MAGNITUDE:e} in magnitude (SI units), found {v:e}")))
            }
            Some(v) => Err(self.error(key, format!("must be finite, found {v}"))),
            None => Ok(()),
        }
    }

    fn positive(&self, key: &str, value: f64) -> Result<f64, GeometryError> {
        self.finite(key, &[value])?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(self.error(key, format!("must be positive, found {value}")))
        }
    }
}

/// A geometry or payload file's text.
fn read(path: &Path) -> Result<String, GeometryError> {
    std::fs::read_to_string(path).map_err(|e| GeometryError {
        file: path.to_path_buf(),
        key: String::new(),
        chain: None,
        message: format!("cannot read: {e}"),
    })
}

impl Rig {
    /// Reads and validates a geometry file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Rig, GeometryError> {
        let path = path.as_ref();
        Rig::from_toml_str(&read(path)?, path)
    }

    /// Parses and validates geometry text; `file` is only used in messages.
    pub fn from_toml_str(text: &str, file: impl AsRef<Path>) -> Result<Rig, GeometryError> {
        let file = file.as_ref();
        let error = |key: String, chain, message| GeometryError { file: file.to_path_buf(), key, chain, message };
        let syntax = |e: toml::de::Error| error(String::new(), None, short_message(text, &e));
        let table: toml::Table = text.parse().map_err(syntax)?;
        check_shapes(&table).map_err(|(key, chain, message)| error(key, chain, message))?;
        // From the text again, not the table: the spans give the line of a misspelt key.
        let raw: GeometryFile = toml::from_str(text).map_err(syntax)?;
        validate(raw, file)
    }

    /// The default rig shipped with the crate (`model/geometry/wind_tunnel.toml`).
    pub fn wind_tunnel() -> Rig {
        Rig::from_toml_str(DEFAULT_GEOMETRY, DEFAULT_GEOMETRY_PATH).expect("the shipped default geometry is valid")
    }
}

/// A parser message on one line, with where it is and at most a few hundred characters: a
/// 50 MB one-line file must not come back as a 100 MB message.
fn short_message(text: &str, error: &toml::de::Error) -> String {
    const LONGEST: usize = 300;
    let mut message: String = error.message().split_whitespace().collect::<Vec<_>>().join(" ");
    if message.chars().count() > LONGEST {
        message = message.chars().take(LONGEST).collect::<String>() + "…";
    }
    match error.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

/// What a TOML value is, for a message.
fn kind(v: &toml::Value) -> String {
    match v {
        toml::Value::Array(items) => format!("an array of {}", items.len()),
        toml::Value::Table(_) => "a table".to_string(),
        other => format!("a {}", other.type_str()),
    }
}

/// `value`, where given, is `len` numbers.
fn numbers(
    key: &str,
    chain: Option<usize>,
    value: Option<&toml::Value>,
    len: usize,
) -> Result<(), (String, Option<usize>, String)> {
    match value {
        None => Ok(()),
        Some(toml::Value::Array(items))
            if items.len() == len && items.iter().all(|i| i.is_float() || i.is_integer()) =>
        {
            Ok(())
        }
        Some(other) => Err((key.to_string(), chain, format!("must be {len} numbers, found {}", kind(other)))),
    }
}

/// The shapes serde would bend: a table written as an array (read by position) and arrays of
/// the wrong length (cut to size). `(key, chain, message)` of the first wrong one.
fn check_shapes(table: &toml::Table) -> Result<(), (String, Option<usize>, String)> {
    let section = |name: &str| -> Result<Option<&toml::Table>, (String, Option<usize>, String)> {
        match table.get(name) {
            None => Ok(None),
            Some(toml::Value::Table(t)) => Ok(Some(t)),
            Some(other) => Err((name.to_string(), None, format!("must be a table ([{name}]), found {}", kind(other)))),
        }
    };
    numbers("gravity", None, table.get("gravity"), 3)?;
    for name in ["slider", "strut"] {
        section(name)?;
    }
    if let Some(home) = section("home")? {
        numbers("home.position", None, home.get("position"), 3)?;
    }
    if let Some(platform) = section("platform")? {
        platform_shapes(platform)?;
    }
    match table.get("chain") {
        None => {}
        Some(toml::Value::Array(chains)) => {
            for (index, chain) in chains.iter().enumerate() {
                let number = Some(index + 1);
                let toml::Value::Table(chain) = chain else {
                    return Err((
                        "chain".into(),
                        number,
                        format!("must be a table ([[chain]]), found {}", kind(chain)),
                    ));
                };
                for key in ["rail_point", "rail_direction", "joint"] {
                    numbers(key, number, chain.get(key), 3)?;
                }
                numbers("stroke", number, chain.get("stroke"), 2)?;
            }
        }
        Some(other) => return Err(("chain".into(), None, format!("must be [[chain]] tables, found {}", kind(other)))),
    }
    Ok(())
}

/// [`check_shapes`] for a `[platform]` table.
fn platform_shapes(platform: &toml::Table) -> Result<(), (String, Option<usize>, String)> {
    numbers("platform.com", None, platform.get("com"), 3)?;
    match platform.get("inertia") {
        Some(toml::Value::Array(rows)) if rows.len() == 3 => {
            for row in rows {
                numbers("platform.inertia", None, Some(row), 3)?;
            }
        }
        None => {}
        Some(other) => {
            return Err((
                "platform.inertia".into(),
                None,
                format!("must be 3 rows of 3 numbers, found {}", kind(other)),
            ))
        }
    }
    Ok(())
}

/// Path of the default geometry file, relative to the workspace root.
pub const DEFAULT_GEOMETRY_PATH: &str = "model/geometry/wind_tunnel.toml";
/// Text of the default geometry file.
pub const DEFAULT_GEOMETRY: &str = include_str!("../geometry/wind_tunnel.toml");

/// A rig's or payload's name: it becomes a file name and (for a rig) the FMU's C model identifier.
fn check_name(name: &str, check: &Checker) -> Result<(), GeometryError> {
    let is_identifier = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if name.len() > MAX_NAME_LENGTH {
        let start: String = name.chars().take(24).collect();
        return Err(check.error(
            "name",
            format!("must be at most {MAX_NAME_LENGTH} characters, found {} (\"{start}…\")", name.len()),
        ));
    }
    if !is_identifier {
        return Err(check.error("name", format!("must be a C identifier (letters, digits, _), found {name:?}")));
    }
    Ok(())
}

/// The `[platform]` table, checked.
fn validate_platform(raw: &PlatformTable, check: &Checker) -> Result<PlatformInertia, GeometryError> {
    let platform = PlatformInertia {
        mass: raw.mass,
        com: Vector3::from(raw.com),
        inertia: Matrix3::from_row_slice(raw.inertia.as_flattened()),
    };
    check.finite("platform.com", &raw.com)?;
    check.finite("platform.inertia", raw.inertia.as_flattened())?;
    platform.validate().map_err(|(key, message)| check.error(&format!("platform.{key}"), message))?;
    Ok(platform)
}

fn validate(raw: GeometryFile, file: &Path) -> Result<Rig, GeometryError> {
    let mut check = Checker { file, chain: None };
    check_name(&raw.name, &check)?;
    check.finite("gravity", &raw.gravity)?;
    check.finite("home.position", &raw.home.position)?;

    let platform = validate_platform(&raw.platform, &check)?;
    let slider_mass = check.positive("slider.mass", raw.slider.mass)?;

    let length = check.positive("strut.length", raw.strut.length)?;
    let strut_mass = check.positive("strut.mass", raw.strut.mass)?;
    let com_fraction = raw.strut.com_fraction.unwrap_or(0.5);
    check.finite("strut.com_fraction", &[com_fraction])?;
    if !(0.0..=1.0).contains(&com_fraction) {
        return Err(check.error("strut.com_fraction", format!("must be in [0, 1], found {com_fraction}")));
    }
    let transverse_inertia = raw.strut.transverse_inertia.unwrap_or(strut_mass * length * length / 12.0);
    check.finite("strut.transverse_inertia", &[transverse_inertia])?;
    if transverse_inertia < 0.0 {
        return Err(
            check.error("strut.transverse_inertia", format!("must not be negative, found {transverse_inertia}"))
        );
    }
    let elasticity = validate_elasticity(&raw.strut, &check)?;
    let strut = Strut { length, mass: strut_mass, com_fraction, transverse_inertia, elasticity };

    if raw.chain.len() != 6 {
        return Err(
            check.error("chain", format!("a 6-PSU rig needs exactly six [[chain]] tables, found {}", raw.chain.len()))
        );
    }
    let mut chains = Vec::with_capacity(6);
    for (index, table) in raw.chain.iter().enumerate() {
        check.chain = Some(index + 1);
        chains.push(validate_chain(table, &check)?);
    }
    let chains: [Chain; 6] = chains.try_into().expect("six chains were checked above");

    let home = Vector3::from(raw.home.position);
    for (index, chain) in chains.iter().enumerate() {
        check.chain = Some(index + 1);
        check_home_pose(chain, home, length, &check)?;
    }
    check.chain = None;

    let rig = Rig { name: raw.name, gravity: Vector3::from(raw.gravity), home, platform, slider_mass, strut, chains };
    // Regular at home, or an FMU singular everywhere near it (two chains alike, say).
    let condition =
        rig.jacobian(&nalgebra::Vector6::zeros()).map_or(f64::INFINITY, |j| kinematics::condition_number(&j));
    if condition.is_nan() || condition > kinematics::DEFAULT_MAX_JACOBIAN_CONDITION {
        return Err(check.error(
            "chain",
            format!(
                "the home pose is singular: Jacobian condition number {condition:.3e} above {:e} (are two chains alike?)",
                kinematics::DEFAULT_MAX_JACOBIAN_CONDITION
            ),
        ));
    }
    Ok(rig)
}

/// E and A come together or not at all; the damping needs them.
fn validate_elasticity(strut: &StrutTable, check: &Checker) -> Result<Option<StrutElasticity>, GeometryError> {
    let (youngs_modulus, section_area) = match (strut.youngs_modulus, strut.section_area) {
        (None, None) => {
            if strut.axial_damping.is_some() {
                return Err(check.error(
                    "strut.axial_damping",
                    "needs strut.youngs_modulus and strut.section_area (a rigid strut has no damper)",
                ));
            }
            return Ok(None);
        }
        (Some(_), None) => {
            return Err(check.error("strut.section_area", "is needed with strut.youngs_modulus (k = E·A/l0)"))
        }
        (None, Some(_)) => {
            return Err(check.error("strut.youngs_modulus", "is needed with strut.section_area (k = E·A/l0)"))
        }
        (Some(e), Some(a)) => (e, a),
    };
    // Pa are large numbers: only finiteness bounds E, and k = E·A/l0 must be usable.
    if !(youngs_modulus.is_finite() && youngs_modulus > 0.0) {
        return Err(check.error("strut.youngs_modulus", format!("must be positive and finite, found {youngs_modulus}")));
    }
    let section_area = check.positive("strut.section_area", section_area)?;
    let axial_damping = strut.axial_damping.unwrap_or(0.0);
    check.finite("strut.axial_damping", &[axial_damping])?;
    if axial_damping < 0.0 {
        return Err(check.error("strut.axial_damping", format!("must not be negative, found {axial_damping}")));
    }
    let stiffness = youngs_modulus * section_area / strut.length;
    if !(stiffness.is_finite() && stiffness <= MAX_STIFFNESS) {
        return Err(check.error(
            "strut.youngs_modulus",
            format!("gives an axial stiffness E·A/l0 = {stiffness:e} N/m, above {MAX_STIFFNESS:e}"),
        ));
    }
    Ok(Some(StrutElasticity { youngs_modulus, section_area, axial_damping }))
}

fn validate_chain(table: &ChainTable, check: &Checker) -> Result<Chain, GeometryError> {
    check.finite("rail_point", &table.rail_point)?;
    check.finite("joint", &table.joint)?;
    let direction = Vector3::from(table.rail_direction.unwrap_or([1.0, 0.0, 0.0]));
    check.finite("rail_direction", direction.as_slice())?;
    let norm = direction.norm();
    if norm < 1e-12 {
        return Err(check.error("rail_direction", "must not be zero"));
    }
    let branch = match table.branch {
        1 => 1.0,
        -1 => -1.0,
        other => return Err(check.error("branch", format!("must be +1 or -1, found {other}"))),
    };
    if let Some([low, high]) = table.stroke {
        check.finite("stroke", &[low, high])?;
        if low >= high {
            return Err(check.error("stroke", format!("must be [min, max] with min < max, found [{low}, {high}]")));
        }
    }
    Ok(Chain {
        rail_point: Vector3::from(table.rail_point),
        rail_direction: direction / norm,
        joint: Vector3::from(table.joint),
        branch,
        stroke: table.stroke,
    })
}

fn check_home_pose(chain: &Chain, home: Vector3<f64>, length: f64, check: &Checker) -> Result<(), GeometryError> {
    match kinematics::chain_position(chain, length, &home, &Matrix3::identity()) {
        ChainPosition::Unreachable { short_by } => Err(check.error(
            "joint",
            format!("unreachable at the home pose: the strut is {:.1} mm too short to reach the rail", short_by * 1e3),
        )),
        ChainPosition::Reached { s, strut_rail_angle, .. } => {
            let angle_deg = strut_rail_angle.to_degrees();
            if angle_deg < MIN_STRUT_RAIL_ANGLE_DEG {
                return Err(check.error(
                    "joint",
                    format!(
                        "near-singular at the home pose: the strut is {angle_deg:.2}° from perpendicular \
                         to its rail (at least {MIN_STRUT_RAIL_ANGLE_DEG}° needed)"
                    ),
                ));
            }
            match chain.stroke {
                Some([low, high]) if !(low..=high).contains(&s) => Err(check.error(
                    "stroke",
                    format!("the home slider position s = {s:.4} m is outside the stroke [{low}, {high}]"),
                )),
                _ => Ok(()),
            }
        }
    }
}

/// An aircraft model on the platform: the platform's mass, CoM and inertia as one named set,
/// from a payload file (`name`, then a `[platform]` table as in a geometry file).
#[derive(Clone, Debug, PartialEq)]
pub struct Payload {
    /// A C identifier (the parameter set's and its file's name); the file's stem if not given.
    pub name: String,
    pub platform: PlatformInertia,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadFile {
    name: Option<String>,
    platform: PlatformTable,
}

impl Payload {
    /// Reads and validates a payload file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Payload, GeometryError> {
        let path = path.as_ref();
        Payload::from_toml_str(&read(path)?, path)
    }

    /// Parses and validates payload text; `file` names it in messages and gives the default name.
    pub fn from_toml_str(text: &str, file: impl AsRef<Path>) -> Result<Payload, GeometryError> {
        let file = file.as_ref();
        let check = Checker { file, chain: None };
        let syntax = |e: toml::de::Error| check.error("", short_message(text, &e));
        let table: toml::Table = text.parse().map_err(syntax)?;
        match table.get("platform") {
            Some(toml::Value::Table(platform)) => platform_shapes(platform),
            Some(other) => {
                Err(("platform".into(), None, format!("must be a table ([platform]), found {}", kind(other))))
            }
            None => Ok(()),
        }
        .map_err(|(key, _, message)| check.error(&key, message))?;
        let raw: PayloadFile = toml::from_str(text).map_err(syntax)?;
        let name = match raw.name {
            Some(name) => name,
            None => file.file_stem().map(|stem| stem.to_string_lossy().into_owned()).unwrap_or_default(),
        };
        check_name(&name, &check)?;
        Ok(Payload { name, platform: validate_platform(&raw.platform, &check)? })
    }
}

impl PlatformInertia {
    /// The ten values in the order of the models' `Key::Platform` signals: mass, CoM (x, y, z),
    /// then Ixx, Iyy, Izz, Ixy, Ixz, Iyz.
    pub fn values(&self) -> [f64; 10] {
        let (c, i) = (&self.com, &self.inertia);
        [self.mass, c.x, c.y, c.z, i[(0, 0)], i[(1, 1)], i[(2, 2)], i[(0, 1)], i[(0, 2)], i[(1, 2)]]
    }

    /// The inverse of [`PlatformInertia::values`] (the inertia symmetric by construction).
    pub fn from_values(values: &[f64; 10]) -> PlatformInertia {
        let [mass, cx, cy, cz, ixx, iyy, izz, ixy, ixz, iyz] = *values;
        PlatformInertia {
            mass,
            com: Vector3::new(cx, cy, cz),
            inertia: Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz),
        }
    }

    /// Physical plausibility; on failure the offending key (`mass`, `inertia`) and a message.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let bound = |what: &'static str, values: &[f64]| match values.iter().find(|v| !usable(**v)) {
            Some(v) => Err((what, format!("must be finite and at most {MAX_MAGNITUDE:e} in magnitude, found {v:e}"))),
            None => Ok(()),
        };
        bound("mass", &[self.mass])?;
        if self.mass <= 0.0 {
            return Err(("mass", format!("must be positive, found {}", self.mass)));
        }
        bound("com", self.com.as_slice())?;
        let inertia = &self.inertia;
        bound("inertia", inertia.as_slice())?;
        let scale = inertia.amax().max(f64::MIN_POSITIVE);
        let asymmetry = (inertia - inertia.transpose()).amax();
        if asymmetry > 1e-12 * scale {
            return Err(("inertia", format!("must be symmetric, off-diagonal entries differ by {asymmetry:e}")));
        }
        // An iteration limit: no hang on any input (a bounded 3×3 converges in a few sweeps).
        let Some(eigen) = SymmetricEigen::try_new(*inertia, 5.0 * f64::EPSILON, 1000) else {
            return Err(("inertia", "has no principal moments (their iteration does not converge)".to_string()));
        };
        let mut moments = eigen.eigenvalues;
        moments.as_mut_slice().sort_by(f64::total_cmp);
        if moments[0] <= 0.0 {
            return Err((
                "inertia",
                format!("must be positive definite, smallest principal moment is {:e}", moments[0]),
            ));
        }
        // Any real body has each principal moment at most the sum of the other two.
        if moments[2] > (moments[0] + moments[1]) * (1.0 + 1e-12) {
            return Err((
                "inertia",
                format!(
                    "breaks the triangle inequality: principal moments {:.6}, {:.6}, {:.6} (largest exceeds the sum of the others)",
                    moments[0], moments[1], moments[2]
                ),
            ));
        }
        Ok(())
    }
}
