//! A fixed number of co-simulation steps through the C API, for instruction counts:
//!
//!     cargo build --release -p psu6-fmu --example steps
//!     valgrind --tool=callgrind target/release/examples/steps SEQUENCE N
//!
//! SEQUENCE is `evaluate` (the generated code alone), `rigid-fmi2-a`, `rigid-fmi2-b`,
//! `rigid-fmi3-a`, `rigid-fmi3-b` ((a) 24 slider outputs, (b) and `jacobian_condition`),
//! `elastic-fmi2`, `elastic-fmi3`, `rigid-fmi2-jacobian` and `rigid-fmi3-jacobian` (the inputs
//! set, then the full Jacobian of the 25 Real outputs by 24 directional derivatives) or
//! `rigid-fmi2-read-jacobian` (the 25 outputs read before the Jacobian). Instantiation and
//! setup cost the same for any N: the difference between two counts divided by the difference
//! in N is the cost of one step.

#[path = "../benches/harness/mod.rs"]
mod harness;

use harness::{Model, Stepper};

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(sequence), Some(n)) = (args.next(), args.next().and_then(|n| n.parse::<usize>().ok())) else {
        eprintln!("usage: steps SEQUENCE N (see the source for the sequences)");
        std::process::exit(2)
    };
    let mut sum = 0.0;
    if sequence == "evaluate" {
        let inputs: Vec<[f64; 24]> = (0..1000).map(|k| harness::inputs(k as f64 * harness::STEP)).collect();
        for k in 0..n {
            let inputs = &inputs[k % inputs.len()];
            let part = |i: usize| -> [f64; 6] { inputs[6 * i..6 * i + 6].try_into().unwrap() };
            let platform = std::hint::black_box(psu6_equations::PLATFORM_DEFAULT);
            sum += psu6_equations::evaluate(&part(0), &part(1), &part(2), &part(3), &platform).unwrap().forces[0];
        }
    } else if let Some((fmi3, outputs_first)) = match sequence.as_str() {
        "rigid-fmi2-jacobian" => Some((false, false)),
        "rigid-fmi2-read-jacobian" => Some((false, true)),
        "rigid-fmi3-jacobian" => Some((true, false)),
        _ => None,
    } {
        let mut stepper = Stepper::new(harness::library(), Model::Rigid, fmi3, harness::rigid_outputs(true));
        let mut jacobian = vec![0.0; 25 * 24];
        for _ in 0..n {
            stepper.jacobian(&mut jacobian, outputs_first);
            sum += jacobian[0];
        }
    } else {
        let (model, fmi3, outputs) = match sequence.as_str() {
            "rigid-fmi2-a" => (Model::Rigid, false, harness::rigid_outputs(false)),
            "rigid-fmi2-b" => (Model::Rigid, false, harness::rigid_outputs(true)),
            "rigid-fmi3-a" => (Model::Rigid, true, harness::rigid_outputs(false)),
            "rigid-fmi3-b" => (Model::Rigid, true, harness::rigid_outputs(true)),
            "elastic-fmi2" => (Model::Elastic, false, harness::elastic_outputs()),
            "elastic-fmi3" => (Model::Elastic, true, harness::elastic_outputs()),
            other => {
                eprintln!("unknown sequence {other:?}");
                std::process::exit(2)
            }
        };
        let mut stepper = Stepper::new(harness::library(), model, fmi3, outputs);
        for _ in 0..n {
            sum += stepper.advance()[0];
        }
    }
    println!("{sequence}: {n} steps, sum of the first output {sum:e}");
}
