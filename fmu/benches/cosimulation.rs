//! Co-simulation steps through the C API of the built library, loaded as an importer loads an
//! FMU (dlopen), over a six-axis motion at 1 ms steps, FMI 2 and FMI 3:
//! - the rigid FMU, (a) reading the 24 slider outputs and (b) those and `jacobian_condition`,
//!   against the generated `evaluate` alone on the same inputs (targets: (a) at most 1.5×,
//!   (b) at most 3×);
//! - the elastic FMU reading F1..F6 and the six pose errors (target: at least 200× real time);
//! - the rigid FMU's full Jacobian of its 25 Real outputs, the inputs set and one directional
//!   derivative per input, FMI 2 and FMI 3 (target: at most 8× the generated evaluate).
//!
//! `cargo bench -p psu6-fmu`: criterion's time per step, then the ratios and real-time factors
//! from one interleaved run (`cargo bench -p psu6-fmu -- zzz_no_bench` skips criterion's).
//! `cargo run --release -p psu6-fmu --example steps` runs a fixed number of steps for callgrind.

#[path = "harness/mod.rs"]
mod harness;

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use harness::{Model, Stepper};

const JACOBIANS: [&str; 2] =
    ["rigid FMI 2 full Jacobian (25 outputs × 24 inputs)", "rigid FMI 3 full Jacobian (25 outputs × 24 inputs)"];

/// A fixed list of evaluations of the generated code alone, on the inputs the steps set.
struct Evaluations {
    inputs: Vec<[f64; 24]>,
    next: usize,
}

impl Evaluations {
    fn new() -> Evaluations {
        Evaluations { inputs: (0..1000).map(|k| harness::inputs(k as f64 * harness::STEP)).collect(), next: 0 }
    }

    fn run(&mut self) -> f64 {
        let inputs = &self.inputs[self.next % self.inputs.len()];
        self.next += 1;
        let part = |k: usize| -> [f64; 6] { inputs[6 * k..6 * k + 6].try_into().unwrap() };
        let platform = psu6_equations::PLATFORM_DEFAULT;
        let solution = psu6_equations::evaluate(&part(0), &part(1), &part(2), &part(3), black_box(&platform));
        solution.unwrap().forces[0]
    }
}

/// The rigid FMU's sequences and the elastic FMU's step, FMI 2 then FMI 3.
fn steppers(library: *mut std::ffi::c_void) -> Vec<(&'static str, Stepper)> {
    let mut all = Vec::new();
    for fmi3 in [false, true] {
        let names: [&'static str; 3] = if fmi3 {
            ["rigid FMI 3 (a) 24 outputs", "rigid FMI 3 (b) 24 outputs + jacobian_condition", "elastic FMI 3"]
        } else {
            ["rigid FMI 2 (a) 24 outputs", "rigid FMI 2 (b) 24 outputs + jacobian_condition", "elastic FMI 2"]
        };
        all.push((names[0], Stepper::new(library, Model::Rigid, fmi3, harness::rigid_outputs(false))));
        all.push((names[1], Stepper::new(library, Model::Rigid, fmi3, harness::rigid_outputs(true))));
        all.push((names[2], Stepper::new(library, Model::Elastic, fmi3, harness::elastic_outputs())));
    }
    all
}

fn bench(c: &mut Criterion) {
    let library = harness::library();
    let mut group = c.benchmark_group("co-simulation step (1 ms, six-axis motion)");
    let mut evaluations = Evaluations::new();
    group.bench_function("generated evaluate alone", |b| b.iter(|| black_box(evaluations.run())));
    for (name, mut stepper) in steppers(library) {
        group.bench_function(name, |b| b.iter(|| black_box(stepper.advance()[0])));
    }
    let mut jacobian = vec![0.0; 25 * 24];
    for (name, fmi3) in JACOBIANS.into_iter().zip([false, true]) {
        let mut stepper = Stepper::new(library, Model::Rigid, fmi3, harness::rigid_outputs(true));
        group.bench_function(name, |b| b.iter(|| stepper.jacobian(black_box(&mut jacobian), false)));
    }
    group.finish();
}

/// Rounds of each sequence in turn.
const ROUNDS: usize = 401;
/// Steps of a round: short, so that some rounds of every sequence fall where the shared machine
/// is quiet.
const ROUND_STEPS: usize = 200;

/// Interleaved rounds of each sequence: its fastest round against the generated code's fastest
/// (load on the machine only ever adds time, so the fastest is the least disturbed; the median
/// round's ratio is printed beside it), and the elastic FMU's real-time factor.
fn ratios() {
    let library = harness::library();
    let mut evaluations = Evaluations::new();
    let mut steppers = steppers(library);
    let mut seconds = vec![Vec::new(); steppers.len() + 1 + JACOBIANS.len()];
    let mut jacobian_steppers: Vec<Stepper> =
        [false, true].map(|fmi3| Stepper::new(library, Model::Rigid, fmi3, harness::rigid_outputs(true))).into();
    let mut jacobian = vec![0.0; 25 * 24];
    for _ in 0..ROUNDS {
        for (k, stepper) in jacobian_steppers.iter_mut().enumerate() {
            seconds[steppers.len() + 1 + k].push(round(|| stepper.jacobian(black_box(&mut jacobian), false)));
        }
        seconds[0].push(round(|| {
            black_box(evaluations.run());
        }));
        for (k, (_, stepper)) in steppers.iter_mut().enumerate() {
            seconds[k + 1].push(round(|| {
                black_box(stepper.advance()[0]);
            }));
        }
    }
    // (fastest, median) per sequence.
    let rounds: Vec<(f64, f64)> = seconds
        .iter_mut()
        .map(|v| {
            v.sort_by(f64::total_cmp);
            (v[0], v[v.len() / 2])
        })
        .collect();
    let ratio = |k: usize| (rounds[k].0 / rounds[0].0, rounds[k].1 / rounds[0].1);
    println!(
        "generated evaluate alone: {:.0} ns (fastest of {ROUNDS} rounds of {ROUND_STEPS} steps; median round {:.0} ns)",
        rounds[0].0 * 1e9,
        rounds[0].1 * 1e9
    );
    for (k, (name, _)) in steppers.iter().enumerate() {
        let ((step, _), (fastest, median)) = (rounds[k + 1], ratio(k + 1));
        if name.starts_with("rigid") {
            let target = if name.contains("(a)") { 1.5 } else { 3.0 };
            println!(
                "{name}: {:.0} ns a step, {fastest:.2}x the generated evaluate (target at most {target}x; median rounds {median:.2}x)",
                step * 1e9
            );
        } else {
            // With the evaluate ratio, which depends less on how busy the machine is.
            println!(
                "{name}: {:.0}x faster than real time (target at least 200x), a step {fastest:.1}x the generated evaluate (median rounds {median:.1}x)",
                harness::STEP / step
            );
        }
    }
    for (j, name) in JACOBIANS.iter().enumerate() {
        let k = steppers.len() + 1 + j;
        let (fastest, median) = ratio(k);
        println!(
            "{name}: {:.0} ns, {fastest:.2}x the generated evaluate (target at most 8x; median rounds {median:.2}x)",
            rounds[k].0 * 1e9
        );
    }
}

/// The time of one step of `step`, from a round of [`ROUND_STEPS`].
fn round(mut step: impl FnMut()) -> f64 {
    let start = Instant::now();
    for _ in 0..ROUND_STEPS {
        step();
    }
    start.elapsed().as_secs_f64() / ROUND_STEPS as f64
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    ratios();
}
