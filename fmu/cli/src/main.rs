//! `psu6`: build the FMUs, run the paper's pitch case or any motion, write CSV and plots, check a
//! geometry. Run it in (or point it at, with --workspace) a psu6 checkout to build FMUs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use psu6::simulate::{self, MotionLaw, Samples};
use psu6_model::geometry::DEFAULT_GEOMETRY_PATH;
use psu6_model::{Payload, Rig};

const EXAMPLES: &str = "Examples:
  psu6 fmu                                   build target/fmu/wind_tunnel.fmu and wind_tunnel_fmi3.fmu
  psu6 fmu --geometry my_rig.toml            the same for another rig (target/fmu/<name>.fmu)
  psu6 fmu --payload glider.toml             one more payload in target/fmu/wind_tunnel.ssp
  psu6 simulate                              the paper's pitch case: CSV and plots in target/simulate
  psu6 simulate --motion sine6 --amplitude 5 all six axes, ±5° and ±10 mm
  psu6 simulate --motion recorded.csv        a recorded motion (columns: time and FMU inputs)
  psu6 simulate --model elastic              elastic struts: force ripple, pose error, frequencies
  psu6 check --geometry my_rig.toml          mobility, home forces and the motion's extremes";

#[derive(Parser)]
#[command(version, about = "The 6-PSU wind-tunnel manipulator as FMUs: build, simulate, check", after_help = EXAMPLES)]
struct Cli {
    /// The psu6 source tree to build in (default: the one containing the current folder).
    #[arg(long, global = true, env = "PSU6_WORKSPACE")]
    workspace: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct MotionArgs {
    /// `pitch` (the paper's β = A·sin(2πft)), `sine6` (all six axes), or a CSV file: a `time`
    /// column (s, increasing) and FMU input columns by name, the others 0: x, y, z (m), roll,
    /// pitch, yaw (rad), their `_dot` (m/s, rad/s) and `_ddot` (m/s², rad/s²), load_Fx..load_Fz
    /// (N) and load_Mx..load_Mz (N·m). Quoted names, a byte-order mark and `#` comment lines are
    /// accepted (as fmpy writes them).
    #[arg(long, default_value = "pitch")]
    motion: String,
    /// Angular amplitude of the built-in motions, degrees (translations of sine6: 2 mm per degree) [default: 10].
    #[arg(long, allow_negative_numbers = true)]
    amplitude: Option<f64>,
    /// Frequency of the built-in motions, Hz [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    frequency: Option<f64>,
    /// Duration of the built-in motions, s, sampled every 1 ms [default: 2].
    #[arg(long, allow_negative_numbers = true)]
    duration: Option<f64>,
    /// The most samples a built-in motion may have (they are all held in memory).
    #[arg(long, default_value_t = simulate::MAX_SAMPLES)]
    max_samples: usize,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum ModelChoice {
    Rigid,
    Elastic,
}

#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Via {
    Native,
    Fmu,
}

#[derive(Subcommand)]
enum Command {
    /// Generate, build and package the FMI 2.0 and FMI 3.0 FMUs (each CS + ME) and the SSP package.
    #[command(after_help = EXAMPLES)]
    Fmu {
        /// Geometry file [default: model/geometry/wind_tunnel.toml of the workspace].
        #[arg(long)]
        geometry: Option<PathBuf>,
        /// Folder for the FMUs [default: target/fmu of the workspace].
        #[arg(long)]
        out: Option<PathBuf>,
        /// A payload file (`name`, then `[platform]` mass, com, inertia as in a geometry file):
        /// one more parameter set in the SSP package, one per aircraft model. Repeatable.
        #[arg(long, value_name = "FILE.toml")]
        payload: Vec<PathBuf>,
    },
    /// Run a motion law; write a CSV and PNG plots of slider displacements and forces.
    #[command(after_help = EXAMPLES)]
    Simulate {
        /// Geometry file [default: the built-in wind-tunnel rig].
        #[arg(long)]
        geometry: Option<PathBuf>,
        #[command(flatten)]
        motion: MotionArgs,
        /// `rigid` struts, or `elastic` ones (the geometry's youngs_modulus and section_area):
        /// forces with their ripple, pose error, strut tensions, natural frequencies.
        #[arg(long, value_enum, default_value = "rigid")]
        model: ModelChoice,
        /// Through the generated code natively, or through the built FMU (`psu6 fmu` first; rigid model).
        #[arg(long, value_enum, default_value = "native")]
        via: Via,
        /// The FMU for `--via fmu` [default: the workspace's target/fmu/<name>.fmu].
        #[arg(long)]
        fmu: Option<PathBuf>,
        /// Folder for the CSV and the plots.
        #[arg(long, default_value = "target/simulate")]
        out: PathBuf,
    },
    /// Validate a geometry and report mobility, home pose, Jacobian condition and the motion's extremes.
    #[command(after_help = EXAMPLES)]
    Check {
        /// Geometry file [default: the built-in wind-tunnel rig].
        #[arg(long)]
        geometry: Option<PathBuf>,
        #[command(flatten)]
        motion: MotionArgs,
    },
}

impl MotionArgs {
    fn samples(&self) -> Result<(String, Samples), String> {
        let (amplitude_deg, frequency) = (self.amplitude.unwrap_or(10.0), self.frequency.unwrap_or(1.0));
        let law = match self.motion.as_str() {
            "pitch" => MotionLaw::Pitch { amplitude_deg, frequency },
            "sine6" => MotionLaw::Sine6 { amplitude_deg, frequency },
            file if file.ends_with(".csv") => {
                let given =
                    [("--amplitude", self.amplitude), ("--frequency", self.frequency), ("--duration", self.duration)];
                if let Some((option, _)) = given.iter().find(|(_, v)| v.is_some()) {
                    return Err(format!("{option} is for the built-in motions; {file} gives its own samples"));
                }
                MotionLaw::File(PathBuf::from(file))
            }
            other => return Err(format!("unknown motion {other:?}: use pitch, sine6 or a .csv file")),
        };
        let name = match &law {
            MotionLaw::File(path) => path.display().to_string(),
            _ => self.motion.clone(),
        };
        Ok((name, Samples::from_law(&law, self.duration.unwrap_or(2.0), self.max_samples)?))
    }
}

/// The rig of `geometry`, or the built-in default.
fn load(geometry: Option<&Path>) -> Result<Rig, String> {
    geometry.map_or_else(|| Ok(Rig::wind_tunnel()), |path| Rig::from_file(path).map_err(|e| e.to_string()))
}

/// Set in the program that [`simulate_in_own_build`] starts, against a loop.
const OWN_BUILD: &str = "PSU6_OWN_BUILD";

/// The generated code in this program is for one rig. For another, the workspace builds psu6
/// for that rig in a target folder of its own, and that program runs with the same arguments.
fn simulate_in_own_build(workspace: Option<&Path>, rig: &Rig, geometry: &Path) -> Result<ExitCode, String> {
    if std::env::var_os(OWN_BUILD).is_some() {
        return Err(format!("the psu6 built for rig `{}` has rig `{}`", rig.name, psu6_equations::RIG_NAME));
    }
    let workspace = psu6::pack::find_workspace(workspace)?;
    let geometry = geometry.canonicalize().map_err(|e| format!("{}: {e}", geometry.display()))?;
    let target = workspace.join("target/rigs").join(&rig.name);
    eprintln!("building psu6 for rig `{}` ({}) in {}", rig.name, geometry.display(), target.display());
    let status = psu6::pack::cargo_build(&workspace, &geometry)
        .args(["--bin", "psu6", "--target-dir"])
        .arg(&target)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if !status.success() {
        return Err(format!("building psu6 for {} failed", geometry.display()));
    }
    let status = std::process::Command::new(target.join("release/psu6"))
        .args(std::env::args_os().skip(1))
        .env(OWN_BUILD, "1")
        .status()
        .map_err(|e| format!("cannot run the psu6 built for rig `{}`: {e}", rig.name))?;
    Ok(if status.success() { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

struct SimulateArgs<'a> {
    geometry: Option<&'a Path>,
    motion: &'a MotionArgs,
    model: ModelChoice,
    via: Via,
    fmu: Option<&'a Path>,
    out: &'a Path,
}

fn simulate(workspace: Option<&Path>, args: SimulateArgs) -> Result<ExitCode, String> {
    let rig = load(args.geometry)?;
    let (name, samples) = args.motion.samples()?;
    if args.model == ModelChoice::Elastic {
        return simulate_elastic(workspace, &args, &rig, &name, &samples);
    }
    let rows = match args.via {
        Via::Native => match args.geometry {
            Some(geometry) if psu6_model::fingerprint(&rig) != psu6_equations::FINGERPRINT => {
                return simulate_in_own_build(workspace, &rig, geometry);
            }
            _ => simulate::run_native(&samples)?,
        },
        Via::Fmu => {
            let fmu = match args.fmu {
                Some(path) => path.to_path_buf(),
                None => psu6::pack::find_workspace(workspace)
                    .map_err(|e| format!("{e}; or name the FMU with --fmu PATH"))?
                    .join("target/fmu")
                    .join(format!("{}.fmu", rig.name)),
            };
            if !fmu.exists() {
                return Err(format!("{} is missing: run `psu6 fmu` for this geometry first", fmu.display()));
            }
            simulate::run_fmu(&fmu, &samples)?
        }
    };
    let out = args.out;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let stem = stem(&rig, &name);
    let csv = out.join(format!("{stem}.csv"));
    std::fs::write(&csv, simulate::csv(&samples, &rows)).map_err(|e| format!("{}: {e}", csv.display()))?;
    let displacement = out.join(format!("{stem}_displacement.png"));
    let force = out.join(format!("{stem}_force.png"));
    let title = format!("rig {}, {name} motion", rig.name);
    // Displacement from the home pose, in mm, as in the paper's figures.
    let home: [f64; 6] = rig.slider_positions(&nalgebra::Vector6::zeros()).map_err(|e| e.to_string())?.into();
    psu6::plot::six_lines(
        &displacement,
        &format!("Slider displacement from home, {title}"),
        "L − L(home) (mm)",
        "L",
        &samples,
        &rows,
        |r| std::array::from_fn(|i| (r.s[i] - home[i]) * 1e3),
    )?;
    psu6::plot::six_lines(&force, &format!("Slider driving force, {title}"), "F (N)", "F", &samples, &rows, |r| {
        r.forces
    })?;
    for path in [csv, displacement, force] {
        println!("{}", path.display());
    }
    let outside = psu6::check::stroke_excursions(&rig, samples.time.iter().copied().zip(rows.iter().map(|r| &r.s)));
    stroke_verdict(&outside)
}

/// The file stem of a run: rig and motion.
fn stem(rig: &Rig, motion_name: &str) -> String {
    let motion =
        Path::new(motion_name).file_stem().map_or(motion_name.to_string(), |s| s.to_string_lossy().into_owned());
    format!("{}_{motion}", rig.name)
}

/// `simulate --model elastic`: the CSV, the elastic forces beside the rigid ones, and the pose error.
fn simulate_elastic(
    workspace: Option<&Path>,
    args: &SimulateArgs,
    rig: &Rig,
    name: &str,
    samples: &Samples,
) -> Result<ExitCode, String> {
    if rig.strut.elasticity.is_none() {
        return Err(format!(
            "rig `{}` has rigid struts: give [strut] youngs_modulus and section_area in its geometry file for --model elastic",
            rig.name
        ));
    }
    if args.via == Via::Fmu {
        return Err("--model elastic runs natively (the same core as the elastic FMU); drop --via fmu".into());
    }
    if let Some(geometry) = args.geometry {
        if psu6_model::fingerprint(rig) != psu6_equations::FINGERPRINT {
            return simulate_in_own_build(workspace, rig, geometry);
        }
    }
    let rows = simulate::run_elastic(samples)?;
    let out = args.out;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let stem = format!("{}_elastic", stem(rig, name));
    let csv = out.join(format!("{stem}.csv"));
    std::fs::write(&csv, simulate::elastic_csv(samples, &rows)).map_err(|e| format!("{}: {e}", csv.display()))?;
    let title = format!("rig {}, {name} motion", rig.name);
    use psu6::plot::{panels, slider_series, Panel};
    let force = out.join(format!("{stem}_force.png"));
    let rigid_panel = Panel {
        title: "rigid struts".into(),
        y_label: "F (N)".into(),
        series: slider_series("F", &rows, |r| r.rigid.forces),
    };
    let elastic_panel = Panel {
        title: "elastic struts".into(),
        y_label: "F (N)".into(),
        series: slider_series("F", &rows, |r| r.forces),
    };
    panels(
        &force,
        Some(&format!("Slider driving force, {title}")),
        &samples.time,
        &[rigid_panel, elastic_panel],
        true,
    )?;
    let pose = out.join(format!("{stem}_pose_error.png"));
    let axes = ["x", "y", "z", "roll", "pitch", "yaw"];
    let series = |range: std::ops::Range<usize>, scale: f64| -> Vec<psu6::plot::Series> {
        range
            .map(|k| psu6::plot::Series {
                label: axes[k].to_string(),
                values: rows.iter().map(|r| r.pose_error[k] * scale).collect(),
                dashed: false,
            })
            .collect()
    };
    let translation =
        Panel { title: "translation".into(), y_label: "actual − commanded (µm)".into(), series: series(0..3, 1e6) };
    let rotation =
        Panel { title: "rotation".into(), y_label: "actual − commanded (µrad)".into(), series: series(3..6, 1e6) };
    panels(&pose, Some(&format!("Pose error, {title}")), &samples.time, &[translation, rotation], false)?;
    for path in [csv, force, pose] {
        println!("{}", path.display());
    }
    let outside =
        psu6::check::stroke_excursions(rig, samples.time.iter().copied().zip(rows.iter().map(|r| &r.rigid.s)));
    stroke_verdict(&outside)
}

/// Failure, with each slider named, when the motion leaves the stroke.
fn stroke_verdict(outside: &[String]) -> Result<ExitCode, String> {
    if outside.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    Err(format!("the motion leaves the sliders' stroke: {}", outside.join("; ")))
}

fn run(cli: Cli) -> Result<ExitCode, String> {
    let workspace = cli.workspace.as_deref();
    match cli.command {
        Command::Fmu { geometry, out, payload } => {
            // Every payload is read before anything is built.
            let payloads = payload
                .into_iter()
                .map(|path| Payload::from_file(&path).map(|p| (path, p)).map_err(|e| e.to_string()))
                .collect::<Result<Vec<_>, _>>()?;
            let root = psu6::pack::find_workspace(workspace)?;
            let geometry = geometry.unwrap_or_else(|| root.join(DEFAULT_GEOMETRY_PATH));
            let out = out.unwrap_or_else(|| root.join("target/fmu"));
            let fmus = psu6::pack::build_fmus(&root, &geometry, &out, &payloads).map_err(|e| e.to_string())?;
            println!("{}\n{}", fmus.fmi2.display(), fmus.fmi3.display());
            if let Some((fmi2, fmi3)) = &fmus.elastic {
                println!("{}\n{}", fmi2.display(), fmi3.display());
            }
            let (ssp, sets) = &fmus.ssp;
            println!("{}", ssp.display());
            eprintln!("the SSP package's parameter sets (the default first): {}", sets.join(", "));
            eprintln!("the FMU binaries need {}", fmus.requirement);
            Ok(ExitCode::SUCCESS)
        }
        Command::Simulate { geometry, motion, model, via, fmu, out } => simulate(
            workspace,
            SimulateArgs { geometry: geometry.as_deref(), motion: &motion, model, via, fmu: fmu.as_deref(), out: &out },
        ),
        Command::Check { geometry, motion } => {
            let rig = load(geometry.as_deref())?;
            let (name, samples) = motion.samples()?;
            let report = psu6::check::report(&rig, &samples, &name)?;
            print!("{}", report.text);
            stroke_verdict(&report.outside_stroke)
        }
    }
}

fn main() -> ExitCode {
    run(Cli::parse()).unwrap_or_else(|message| {
        eprintln!("error: {message}");
        ExitCode::FAILURE
    })
}
