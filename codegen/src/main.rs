//! Prints the generated code and its operation report for a geometry file.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// Derive a rig's Lagrange equations and print them as Rust.
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// Geometry file (TOML).
    #[arg(long, default_value = psu6_model::geometry::DEFAULT_GEOMETRY_PATH)]
    geometry: PathBuf,
    /// Print only the report, not the code.
    #[arg(long)]
    report_only: bool,
    /// Emit every operation as a scalar one, without pairing chains (same numbers, slower).
    #[arg(long)]
    one_lane: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let rig = match psu6_model::Rig::from_file(&args.geometry) {
        Ok(rig) => rig,
        Err(error) => {
            eprintln!("error: {error}");
            return ExitCode::FAILURE;
        }
    };
    let options = psu6_codegen::Options { pair_chains: !args.one_lane };
    let generated = psu6_codegen::generate_with(&rig, &args.geometry.display().to_string(), options);
    if !args.report_only {
        println!("{}", generated.code);
    }
    eprintln!("{}", generated.report);
    ExitCode::SUCCESS
}
