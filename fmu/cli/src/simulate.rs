//! `psu6 simulate`: a motion law through the generated model, natively or through the built
//! FMU, into a CSV of inputs and outputs.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use psu6_model::motion;
use psu6_model::signals::rigid::{self, INPUT_COUNT, TABLE};
use psu6_model::signals::Key;
use psu6_model::Wrench;

/// Sample step of the built-in motion laws, s.
pub const STEP: f64 = 1e-3;

/// Where the platform goes.
#[derive(Clone, Debug, PartialEq)]
pub enum MotionLaw {
    /// The paper's pure pitch β = A·sin(2πft).
    Pitch { amplitude_deg: f64, frequency: f64 },
    /// A multi-sine in all six axes (angles ±A, translations ±A·2 mm/°).
    Sine6 { amplitude_deg: f64, frequency: f64 },
    /// Samples from a CSV with a `time` column and FMU input columns by name.
    File(PathBuf),
}

/// The input names of the FMU, in table order.
pub fn input_names() -> Vec<String> {
    rigid::INPUTS.map(|i| TABLE.name(i).expect("an input")).collect()
}

/// Input samples: times and the 24 inputs (pose, rates, accelerations, load) in table order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Samples {
    pub time: Vec<f64>,
    pub inputs: Vec<[f64; INPUT_COUNT]>,
}

/// The default bound on the samples of a built-in motion: 1000 s at 1 ms, about 200 MB held.
pub const MAX_SAMPLES: usize = 1_000_000;

impl Samples {
    /// The samples of a built-in law (at most `max_samples`) or of a CSV file.
    pub fn from_law(law: &MotionLaw, duration: f64, max_samples: usize) -> Result<Samples, String> {
        /// A law's motion at (amplitude in degrees, frequency, time).
        type Law = fn(f64, f64, f64) -> psu6_model::Motion;
        let (amplitude_deg, frequency, motion_at): (f64, f64, Law) = match law {
            MotionLaw::File(path) => return Samples::from_csv(path),
            MotionLaw::Pitch { amplitude_deg, frequency } => {
                (*amplitude_deg, *frequency, |a, f, t| motion::pure_pitch(a.to_radians(), f, t))
            }
            MotionLaw::Sine6 { amplitude_deg, frequency } => (*amplitude_deg, *frequency, motion::sine6),
        };
        if !(duration > 0.0 && duration.is_finite()) {
            return Err(format!("the duration must be positive, got {duration} s"));
        }
        let samples = (duration / STEP).round() + 1.0;
        if samples > max_samples as f64 {
            return Err(format!(
                "{duration} s at {STEP} s steps is {samples:.0} samples, more than the limit of {max_samples}: \
                 shorten --duration or raise the limit with --max-samples"
            ));
        }
        if !(frequency > 0.0 && frequency.is_finite() && amplitude_deg.is_finite()) {
            return Err(format!(
                "amplitude {amplitude_deg}° and frequency {frequency} Hz must be finite, the frequency positive"
            ));
        }
        let count = (duration / STEP).round() as usize;
        let mut samples = Samples::default();
        for k in 0..=count {
            let t = k as f64 * STEP;
            samples.time.push(t);
            samples.inputs.push(rigid::inputs(&motion_at(amplitude_deg, frequency, t), &Wrench::default()));
        }
        Ok(samples)
    }

    /// Reads a CSV: a `time` column (increasing) and any of the FMU's input columns; the others are 0.
    /// Accepts what fmpy and spreadsheets write: a UTF-8 byte-order mark, quoted names, `#`
    /// comment lines. Errors name the file, line and column.
    pub fn from_csv(path: &Path) -> Result<Samples, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
        let at = |line: usize| format!("{} line {line}", path.display());
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (header_line, header) = lines.next().ok_or_else(|| format!("{}: no header line", path.display()))?;
        let names: Vec<&str> = cells(header).collect();
        let inputs = input_names();
        let mut columns = Vec::new();
        let mut time_column = None;
        for (i, &name) in names.iter().enumerate() {
            if names[..i].contains(&name) {
                return Err(format!("{}: column `{name}` appears twice", at(header_line)));
            }
            if name == "time" {
                time_column = Some(i);
            } else if let Some(k) = inputs.iter().position(|n| n == name) {
                columns.push((i, k));
            } else {
                return Err(format!(
                    "{}: unknown column `{name}` (expected `time` and FMU inputs: {})",
                    at(header_line),
                    inputs.join(", ")
                ));
            }
        }
        let time_column = time_column.ok_or_else(|| format!("{}: no `time` column", at(header_line)))?;
        let mut samples = Samples::default();
        for (number, line) in lines {
            let row: Vec<&str> = cells(line).collect();
            if row.len() != names.len() {
                return Err(format!("{}: {} cells, the header has {}", at(number), row.len(), names.len()));
            }
            let value = |i: usize| -> Result<f64, String> {
                match row[i].parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(format!("{}, column `{}`: {:?} is not a finite number", at(number), names[i], row[i])),
                }
            };
            let t = value(time_column)?;
            if let Some(&last) = samples.time.last() {
                if t <= last {
                    return Err(format!("{}: time {t} does not increase", at(number)));
                }
            }
            let mut u = [0.0; INPUT_COUNT];
            for &(i, k) in &columns {
                u[k] = value(i)?;
            }
            samples.time.push(t);
            samples.inputs.push(u);
        }
        if samples.time.is_empty() {
            return Err(format!("{}: no samples", path.display()));
        }
        Ok(samples)
    }
}

/// The cells of a CSV line, trimmed and without surrounding double quotes.
fn cells(line: &str) -> impl Iterator<Item = &str> {
    line.split(',').map(|cell| {
        let cell = cell.trim();
        cell.strip_prefix('"').and_then(|c| c.strip_suffix('"')).unwrap_or(cell)
    })
}

/// Outputs of one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    pub s: [f64; 6],
    pub s_dot: [f64; 6],
    pub s_ddot: [f64; 6],
    pub forces: [f64; 6],
}

/// The inputs' groups in the generated `evaluate`'s argument order.
fn evaluate_arguments(u: &[f64; INPUT_COUNT]) -> [[f64; 6]; 4] {
    let (motion, load) = rigid::motion_and_load(u);
    [motion.q.into(), motion.qd.into(), motion.qdd.into(), load.values()]
}

/// Through the generated code compiled into this program (for the rig `psu6_equations::RIG_NAME`).
pub fn run_native(samples: &Samples) -> Result<Vec<Row>, String> {
    let platform = psu6_equations::PLATFORM_DEFAULT;
    samples
        .time
        .iter()
        .zip(&samples.inputs)
        .map(|(t, u)| {
            let [q, q_dot, q_ddot, load] = evaluate_arguments(u);
            let at = |e: &dyn std::fmt::Display| format!("t = {}: {e}", psu6_model::display_time(*t));
            let r = psu6_equations::evaluate(&q, &q_dot, &q_ddot, &load, &platform).map_err(|e| at(&e))?;
            // Finite inputs can still overflow (accelerations of 1e308, say).
            let groups: [(Key, &[f64]); 4] = [
                (Key::SliderPosition, &r.s),
                (Key::SliderVelocity, &r.s_dot),
                (Key::SliderAcceleration, &r.s_ddot),
                (Key::SliderForce, &r.forces),
            ];
            if let Some((name, value)) = TABLE.first_non_finite(&groups) {
                return Err(at(&format!("{name} = {value}: the inputs are too large")));
            }
            Ok(Row { s: r.s, s_dot: r.s_dot, s_ddot: r.s_ddot, forces: r.forces })
        })
        .collect()
}

/// The value references (signal indices) of the CSV's slider outputs, in CSV order.
#[cfg(feature = "importer")]
fn row_outputs() -> Vec<u32> {
    use psu6_model::signals::Role;
    rigid::CSV_GROUPS
        .iter()
        .filter(|&&key| TABLE.locate(TABLE.range(key).start).is_some_and(|(g, _)| g.role == Role::Output))
        .flat_map(|&key| TABLE.range(key))
        .map(|i| i as u32)
        .collect()
}

/// Through the built FMI 2.0 FMU, co-simulation, with the `fmi` importer: the outputs of sample
/// k are read once its inputs are set at t_k, before the step from t_k (after it they would be
/// those of the motion extrapolated to t_k+1).
#[cfg(feature = "importer")]
pub fn run_fmu(fmu: &Path, samples: &Samples) -> Result<Vec<Row>, String> {
    use fmi::fmi2::import::Fmi2Import;
    use fmi::fmi2::instance::{CoSimulation as _, Common as _};
    let context = |e: &dyn std::fmt::Display| format!("{}: {e}", fmu.display());
    let import: Fmi2Import = fmi::import::from_path(fmu).map_err(|e| context(&e))?;
    let mut instance = import.instantiate_cs("psu6", false, true).map_err(|e| context(&e))?;
    let start = samples.time[0];
    instance.setup_experiment(None, start, None).map_err(|e| context(&e))?;
    instance.enter_initialization_mode().map_err(|e| context(&e))?;
    instance.exit_initialization_mode().map_err(|e| context(&e))?;
    let inputs: Vec<u32> = rigid::INPUTS.map(|i| i as u32).collect();
    let outputs = row_outputs();
    let mut values = vec![0.0; outputs.len()];
    let mut reachable = [0];
    let mut rows = Vec::with_capacity(samples.time.len());
    for (k, (t, u)) in samples.time.iter().zip(&samples.inputs).enumerate() {
        let step = samples.time.get(k + 1).map_or(STEP, |next| next - t);
        let at = |e: &dyn std::fmt::Display| format!("{}: t = {}: {e}", fmu.display(), psu6_model::display_time(*t));
        instance.set_real(&inputs, u).map_err(|e| at(&e))?;
        instance.get_boolean(&[rigid::REACHABLE as u32], &mut reachable).map_err(|e| at(&e))?;
        if reachable[0] == 0 {
            return Err(at(
                &"the FMU reports no valid solution for these inputs (reachable = false; its log names the chain)",
            ));
        }
        instance.get_real(&outputs, &mut values).map_err(|e| at(&e))?;
        let mut groups = values.chunks_exact(6).map(|group| -> [f64; 6] { group.try_into().expect("six") });
        let mut next = || groups.next().expect("four groups of six");
        rows.push(Row { s: next(), s_dot: next(), s_ddot: next(), forces: next() });
        instance.do_step(*t, step, true).map_err(|e| at(&e))?;
    }
    Ok(rows)
}

/// Without the `importer` feature there is no FMI importer in this program.
#[cfg(not(feature = "importer"))]
pub fn run_fmu(fmu: &Path, _samples: &Samples) -> Result<Vec<Row>, String> {
    Err(format!(
        "--via fmu needs the FMI importer, which this psu6 was built without (it needs libclang): \
         rebuild with `cargo build --release --bin psu6 --features importer` to run {}",
        fmu.display()
    ))
}

/// The CSV header: time, the 18 motion inputs, L1..L6, their rates and accelerations, F1..F6.
pub fn csv_header() -> Vec<String> {
    rigid::csv_columns()
}

/// CSV text, values in shortest exact form.
pub fn csv(samples: &Samples, rows: &[Row]) -> String {
    let mut text = csv_header().join(",");
    text.push('\n');
    for ((t, u), row) in samples.time.iter().zip(&samples.inputs).zip(rows) {
        let (motion, _) = rigid::motion_and_load(u);
        write!(text, "{t:?}").unwrap();
        let outputs = row.s.iter().chain(&row.s_dot).chain(&row.s_ddot).chain(&row.forces);
        for v in motion.q.iter().chain(motion.qd.iter()).chain(motion.qdd.iter()).chain(outputs) {
            write!(text, ",{v:?}").unwrap();
        }
        text.push('\n');
    }
    text
}

/// Outputs of one sample of the elastic model, with the rigid model's forces beside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElasticRow {
    /// The commanded slider motion and the rigid model's forces.
    pub rigid: Row,
    pub forces: [f64; 6],
    pub pose_error: [f64; 6],
    pub tensions: [f64; 6],
    pub frequencies: [f64; 6],
    pub actual: [f64; 6],
}

/// Through the elastic model core the elastic FMUs run (its co-simulation integrator, default
/// tolerance): the inputs of each sample held over the step to the next, as in co-simulation;
/// each row is read once that sample's inputs are set.
pub fn run_elastic(samples: &Samples) -> Result<Vec<ElasticRow>, String> {
    use psu6_fmu::model::{Model, Settable, Which};
    use psu6_model::signals::elastic;
    let rigid_rows = run_native(samples)?;
    let mut model = Model::new(Which::Elastic);
    let read = |model: &mut Model, key: Key| -> Result<[f64; 6], String> {
        let mut values = [0.0; 6];
        let refs: Vec<u32> = elastic::TABLE.range(key).map(|vr| vr as u32).collect();
        model.get_reals(&refs, &mut values).map_err(|e| e.to_string())?;
        Ok(values)
    };
    let input_refs: Vec<u32> = elastic::INPUTS.map(|vr| vr as u32).collect();
    let mut rows = Vec::with_capacity(samples.time.len());
    for (k, ((t, u), rigid)) in samples.time.iter().zip(&samples.inputs).zip(rigid_rows).enumerate() {
        let at = |e: &dyn std::fmt::Display| format!("elastic model, t = {}: {e}", psu6_model::display_time(*t));
        if k == 0 {
            model.start_at(*t);
        } else {
            model.step_to(*t).map_err(|e| at(&e))?;
        }
        model.set_reals(&input_refs, u, Settable::InputsAndParameters).map_err(|(_, e)| at(&e))?;
        if k == 0 {
            model.check_parameters().map_err(|e| at(&e))?;
            model.initialize().map_err(|e| at(&e))?;
        }
        model.update().map_err(|e| at(&e))?;
        rows.push(ElasticRow {
            rigid,
            forces: read(&mut model, Key::SliderForce)?,
            pose_error: read(&mut model, Key::PoseError)?,
            tensions: read(&mut model, Key::StrutTension)?,
            frequencies: read(&mut model, Key::NaturalFrequency)?,
            actual: read(&mut model, Key::ActualPose)?,
        });
    }
    Ok(rows)
}

/// The elastic CSV header: the rigid CSV's columns with the elastic forces as F1..F6, then the
/// rigid forces (`F1_rigid`..), the pose errors, tensions, natural frequencies and actual pose.
pub fn elastic_csv_header() -> Vec<String> {
    use psu6_model::signals::elastic;
    let mut names = rigid::csv_columns();
    names.extend(TABLE.names(Key::SliderForce).into_iter().map(|n| format!("{n}_rigid")));
    for key in elastic::CSV_GROUPS.into_iter().skip(1) {
        names.extend(elastic::TABLE.names(key));
    }
    names
}

/// Elastic CSV text, values in shortest exact form.
pub fn elastic_csv(samples: &Samples, rows: &[ElasticRow]) -> String {
    let mut text = elastic_csv_header().join(",");
    text.push('\n');
    for ((t, u), row) in samples.time.iter().zip(&samples.inputs).zip(rows) {
        let (motion, _) = rigid::motion_and_load(u);
        write!(text, "{t:?}").unwrap();
        let r = &row.rigid;
        let outputs = r.s.iter().chain(&r.s_dot).chain(&r.s_ddot).chain(&row.forces).chain(&r.forces);
        let elastic = row.pose_error.iter().chain(&row.tensions).chain(&row.frequencies).chain(&row.actual);
        for v in motion.q.iter().chain(motion.qd.iter()).chain(motion.qdd.iter()).chain(outputs).chain(elastic) {
            write!(text, ",{v:?}").unwrap();
        }
        text.push('\n');
    }
    text
}
