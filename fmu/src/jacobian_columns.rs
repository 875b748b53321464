//! An importer's Jacobian, a column a call (every output in order, one known), takes a short
//! path ([`crate::instance::current_column`]). Through the C API of FMI 2 (and FMI 2's
//! baseline build) and FMI 3: it gives the bits the general path gives for the same outputs
//! listed backwards, and never a column of inputs or a time since replaced, nor one of a pose
//! that has no solution.

use psu6_model::signals::{Kind, Role};

use crate::model::{Which, EVERY_OUTPUT};
use crate::no_allocation::refs;

/// The C calls the checks make, whichever the FMI version.
trait Api {
    fn set(&mut self, refs: &[u32], values: &[f64]) -> i32;
    fn step(&mut self, time: f64, step: f64) -> i32;
    fn derivative(&mut self, unknowns: &[u32], known: u32, seed: f64, out: &mut [f64]) -> i32;
}

struct Fmi2(*mut std::ffi::c_void);

impl Api for Fmi2 {
    fn set(&mut self, refs: &[u32], values: &[f64]) -> i32 {
        unsafe { crate::fmi2::fmi2SetReal(self.0, refs.as_ptr(), refs.len(), values.as_ptr()) }
    }
    fn step(&mut self, time: f64, step: f64) -> i32 {
        crate::fmi2::fmi2DoStep(self.0, time, step, 1)
    }
    fn derivative(&mut self, unknowns: &[u32], known: u32, seed: f64, out: &mut [f64]) -> i32 {
        let (n, out) = (unknowns.len(), out.as_mut_ptr());
        unsafe { crate::fmi2::fmi2GetDirectionalDerivative(self.0, unknowns.as_ptr(), n, &known, 1, &seed, out) }
    }
}

/// FMI 2's directional derivative in its baseline build, whatever the CPU.
struct Fmi2Baseline(*mut std::ffi::c_void);

impl Api for Fmi2Baseline {
    fn set(&mut self, refs: &[u32], values: &[f64]) -> i32 {
        Fmi2(self.0).set(refs, values)
    }
    fn step(&mut self, time: f64, step: f64) -> i32 {
        Fmi2(self.0).step(time, step)
    }
    fn derivative(&mut self, unknowns: &[u32], known: u32, seed: f64, out: &mut [f64]) -> i32 {
        let (n, out) = (unknowns.len(), out.as_mut_ptr());
        unsafe { crate::fmi2::directional_derivative(self.0, (unknowns.as_ptr(), n, &known, 1, &seed, out)) }
    }
}

struct Fmi3(*mut std::ffi::c_void);

impl Api for Fmi3 {
    fn set(&mut self, refs: &[u32], values: &[f64]) -> i32 {
        unsafe { crate::fmi3::fmi3SetFloat64(self.0, refs.as_ptr(), refs.len(), values.as_ptr(), values.len()) }
    }
    fn step(&mut self, time: f64, step: f64) -> i32 {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        unsafe { crate::fmi3::fmi3DoStep(self.0, time, step, true, &mut event, &mut terminate, &mut early, &mut last) }
    }
    fn derivative(&mut self, unknowns: &[u32], known: u32, seed: f64, out: &mut [f64]) -> i32 {
        let (n, out) = (unknowns.len(), out.as_mut_ptr());
        unsafe { crate::fmi3::fmi3GetDirectionalDerivative(self.0, unknowns.as_ptr(), n, &known, 1, &seed, 1, out, n) }
    }
}

/// Input `i` of state `k`: pose, rates, accelerations and load of the sizes a rig sees, each
/// its own mix of sines.
fn input(k: usize, i: usize) -> f64 {
    let wave = ((k * 7 + i * 13) as f64 * 0.37).sin();
    let angle = matches!(i % 6, 3..6) && i < 18;
    match i / 6 {
        0 => wave * 0.02 * if angle { 5.0 } else { 1.0 },
        1 => wave * 0.1 * if angle { 5.0 } else { 1.0 },
        2 => wave * if angle { 5.0 } else { 1.0 },
        _ => wave * if i < 21 { 300.0 } else { 60.0 },
    }
}

fn columns_agree_with_the_general_path(api: &mut impl Api) {
    let (inputs, outputs) = (refs(Which::Rigid, Role::Input, Kind::Real), refs(Which::Rigid, Role::Output, Kind::Real));
    // The short path serves the outputs in table order: these checks go through it.
    assert_eq!(outputs, EVERY_OUTPUT);
    let backwards: Vec<u32> = outputs.iter().rev().copied().collect();
    let (mut column, mut reversed) = ([0.0; 25], [0.0; 25]);
    let mut time = 0.0;
    for k in 0..20 {
        if k % 3 == 2 {
            // The time moves on, the inputs stay: the motion is extrapolated, the table is stale.
            assert_eq!(api.step(time, 0.01), 0);
            time += 0.01;
        } else {
            let values: Vec<f64> = (0..inputs.len()).map(|i| input(k, i)).collect();
            assert_eq!(api.set(&inputs, &values), 0);
        }
        for (u, &known) in inputs.iter().enumerate() {
            let seed = 1.0 + 0.25 * u as f64;
            // The first known of a state in the short path's shape: it must not find the last
            // state's table current.
            assert_eq!(api.derivative(&outputs, known, seed, &mut column), 0);
            assert_eq!(api.derivative(&backwards, known, seed, &mut reversed), 0);
            reversed.reverse();
            assert_eq!(column.map(f64::to_bits), reversed.map(f64::to_bits), "state {k}, input {u}");
            assert!(column.iter().any(|d| *d != 0.0), "state {k}, input {u}");
        }
    }
    // No solution: an error, not the last valid column.
    let mut values: Vec<f64> = (0..inputs.len()).map(|i| input(0, i)).collect();
    values[2] = 10.0;
    assert_eq!(api.set(&inputs, &values), 0);
    assert_eq!(api.derivative(&outputs, inputs[0], 1.0, &mut column), 3);
    assert_eq!(api.derivative(&outputs, inputs[0], 1.0, &mut column), 3);
}

#[test]
fn fmi2_jacobian_columns_have_the_general_paths_bits_and_are_never_stale() {
    use crate::fmi2::*;
    let c = instantiate_quietly(Which::Rigid, "columns");
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
    assert_eq!(fmi2EnterInitializationMode(c), 0);
    assert_eq!(fmi2ExitInitializationMode(c), 0);
    columns_agree_with_the_general_path(&mut Fmi2(c));
    unsafe { fmi2FreeInstance(c) };
    let c = instantiate_quietly(Which::Rigid, "baseline columns");
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
    assert_eq!(fmi2EnterInitializationMode(c), 0);
    assert_eq!(fmi2ExitInitializationMode(c), 0);
    columns_agree_with_the_general_path(&mut Fmi2Baseline(c));
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn fmi3_jacobian_columns_have_the_general_paths_bits_and_are_never_stale() {
    use crate::fmi3::*;
    let c = instantiate_quietly(Which::Rigid, "columns");
    assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), 0);
    assert_eq!(fmi3ExitInitializationMode(c), 0);
    columns_agree_with_the_general_path(&mut Fmi3(c));
    unsafe { fmi3FreeInstance(c) };
}
