//! A co-simulation step through the C API allocates nothing: setting the inputs, doStep,
//! getting every Real output and the Booleans, in FMI 2 and FMI 3, rigid and elastic. Counted per thread by this
//! test binary's allocator, so other tests running at the same time do not count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use psu6_model::signals::{Kind, Role};

use crate::model::Which;

struct Counting;

thread_local!(static ALLOCATIONS: Cell<usize> = const { Cell::new(0) });

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Value references of `which`'s model by role and kind.
pub(crate) fn refs(which: Which, role: Role, kind: Kind) -> Vec<u32> {
    let table = which.table();
    (0..table.len())
        .filter(|&i| table.locate(i).is_some_and(|(g, _)| g.role == role && g.kind == kind))
        .map(|i| i as u32)
        .collect()
}

/// The inputs of step k: a pitch and heave motion with a load.
fn inputs(k: usize, out: &mut [f64]) {
    let t = k as f64 * 1e-3;
    for (i, v) in out.iter_mut().enumerate() {
        *v = 0.0;
        if i == 4 {
            *v = 0.1 * (6.0 * t).sin();
        }
        if i == 2 || i == 18 {
            *v = 0.01 * t + if i == 18 { 100.0 } else { 0.0 };
        }
    }
}

/// 199 FMI 2 co-simulation steps of `which`'s model: set every input, doStep, get every Real
/// output (the elastic natural frequencies, computed when read, among them) and the Booleans,
/// and the outputs' directional derivative along one input.
fn fmi2_steps_do_not_allocate(which: Which) {
    use crate::fmi2::*;
    let c = instantiate_quietly(which, "alloc");
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
    assert_eq!(fmi2EnterInitializationMode(c), 0);
    assert_eq!(fmi2ExitInitializationMode(c), 0);
    let (input_refs, output_refs, booleans) = (
        refs(which, Role::Input, Kind::Real),
        refs(which, Role::Output, Kind::Real),
        refs(which, Role::Output, Kind::Boolean),
    );
    let (mut values, mut outputs, mut flags) = (vec![0.0; input_refs.len()], vec![0.0; output_refs.len()], vec![0; 2]);
    let mut sensitivity = vec![0.0; output_refs.len()];
    let mut step = |k: usize| unsafe {
        inputs(k, &mut values);
        assert_eq!(fmi2SetReal(c, input_refs.as_ptr(), input_refs.len(), values.as_ptr()), 0);
        assert_eq!(fmi2DoStep(c, k as f64 * 1e-3, 1e-3, 1), 0);
        assert_eq!(fmi2GetReal(c, output_refs.as_ptr(), output_refs.len(), outputs.as_mut_ptr()), 0);
        assert_eq!(fmi2GetBoolean(c, booleans.as_ptr(), booleans.len(), flags.as_mut_ptr()), 0);
        let (n, known) = (output_refs.len(), input_refs[k % input_refs.len()]);
        let status =
            fmi2GetDirectionalDerivative(c, output_refs.as_ptr(), n, &known, 1, &1.0, sensitivity.as_mut_ptr());
        assert_eq!(status, 0);
    };
    step(0);
    let before = allocations();
    for k in 1..200 {
        step(k);
    }
    assert_eq!(allocations() - before, 0, "allocations in 199 steps");
    assert!(outputs.iter().all(|v| v.is_finite()) && outputs.iter().any(|v| *v != 0.0) && flags == [1, 1]);
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn fmi2_co_simulation_steps_do_not_allocate() {
    fmi2_steps_do_not_allocate(Which::Rigid);
}

#[test]
fn elastic_fmi2_co_simulation_steps_do_not_allocate() {
    fmi2_steps_do_not_allocate(Which::Elastic);
}

#[test]
fn fmi3_co_simulation_steps_do_not_allocate() {
    use crate::fmi3::*;
    let c = instantiate_quietly(Which::Rigid, "alloc");
    assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), 0);
    assert_eq!(fmi3ExitInitializationMode(c), 0);
    let (input_refs, output_refs, booleans) = (
        refs(Which::Rigid, Role::Input, Kind::Real),
        refs(Which::Rigid, Role::Output, Kind::Real),
        refs(Which::Rigid, Role::Output, Kind::Boolean),
    );
    let (mut values, mut outputs, mut flags) =
        (vec![0.0; input_refs.len()], vec![0.0; output_refs.len()], vec![false; 2]);
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
    let mut step = |k: usize| unsafe {
        inputs(k, &mut values);
        let (n, m, b) = (input_refs.len(), output_refs.len(), booleans.len());
        assert_eq!(fmi3SetFloat64(c, input_refs.as_ptr(), n, values.as_ptr(), n), 0);
        let status = fmi3DoStep(c, k as f64 * 1e-3, 1e-3, true, &mut event, &mut terminate, &mut early, &mut last);
        assert_eq!(status, 0);
        assert_eq!(fmi3GetFloat64(c, output_refs.as_ptr(), m, outputs.as_mut_ptr(), m), 0);
        assert_eq!(fmi3GetBoolean(c, booleans.as_ptr(), b, flags.as_mut_ptr(), b), 0);
    };
    step(0);
    let before = allocations();
    for k in 1..200 {
        step(k);
    }
    assert_eq!(allocations() - before, 0, "allocations in 199 steps");
    assert!(outputs.iter().all(|v| v.is_finite()) && outputs.iter().any(|v| *v != 0.0) && flags == [true, true]);
    unsafe { fmi3FreeInstance(c) };
}
