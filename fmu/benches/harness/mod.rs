//! The built library driven through its C API, loaded as an importer loads an FMU (dlopen):
//! one FMI 2 and one FMI 3 co-simulation instance of either model, each step setting the 24
//! inputs, doing the step and reading a chosen list of Real outputs. Shared by the benchmark
//! and the `steps` example (a fixed number of steps for callgrind).

#![allow(dead_code)] // each user takes what it needs

use std::ffi::{c_char, c_int, c_void, CString};

use psu6_model::signals::{rigid, Key};

#[link(name = "dl")]
extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
}

const RTLD_NOW: c_int = 2;
pub const STEP: f64 = 1e-3;

/// The cdylib cargo built beside the running benchmark or example.
pub fn library() -> *mut c_void {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap();
    let path = [dir.join("libpsu6_fmu.so"), dir.parent().unwrap().join("libpsu6_fmu.so")]
        .into_iter()
        .find(|p| p.exists())
        .expect("cargo builds the cdylib with the benchmark and the examples");
    let path = CString::new(path.to_str().unwrap()).unwrap();
    let handle = unsafe { dlopen(path.as_ptr(), RTLD_NOW) };
    assert!(!handle.is_null());
    handle
}

fn symbol<T: Copy>(library: *mut c_void, name: &str) -> T {
    let name = CString::new(name).unwrap();
    let pointer = unsafe { dlsym(library, name.as_ptr()) };
    assert!(!pointer.is_null(), "{name:?}");
    assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<*mut c_void>());
    unsafe { std::mem::transmute_copy(&pointer) }
}

/// Which model an instance runs (the token chooses it).
#[derive(Clone, Copy, Debug)]
pub enum Model {
    Rigid,
    Elastic,
}

impl Model {
    fn token(self) -> CString {
        let fingerprint = psu6_equations::FINGERPRINT;
        CString::new(match self {
            Model::Rigid => psu6_fmu::facts::guid(fingerprint),
            Model::Elastic => psu6_fmu::facts::elastic_guid(fingerprint),
        })
        .unwrap()
    }
}

/// The inputs of the six-axis motion at t (no load), in table order; both models share them.
pub fn inputs(t: f64) -> [f64; 24] {
    let motion = psu6_model::motion::sine6(3.0, 1.0, t);
    rigid::inputs(&motion, &psu6_model::Wrench::default())
}

/// The value references of the 24 inputs (the same in both models' tables).
pub fn input_refs() -> Vec<u32> {
    let table = &rigid::TABLE;
    (table.range(Key::Pose).start..table.range(Key::Load).end).map(|i| i as u32).collect()
}

type Set2 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64) -> c_int;
type Get2 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64) -> c_int;
type Set3 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> c_int;
type Get3 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> c_int;
#[allow(clippy::type_complexity)]
type Step3 = unsafe extern "C" fn(*mut c_void, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int;

#[repr(C)]
struct Callbacks {
    logger: unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char),
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    environment: *mut c_void,
}

unsafe extern "C" fn quiet2(_: *mut c_void, _: *const c_char, _: c_int, _: *const c_char, _: *const c_char) {}
unsafe extern "C" fn quiet3(_: *mut c_void, _: c_int, _: *const c_char, _: *const c_char) {}

type Derivative2 =
    unsafe extern "C" fn(*mut c_void, *const u32, usize, *const u32, usize, *const f64, *mut f64) -> c_int;
#[allow(clippy::type_complexity)]
type Derivative3 = unsafe extern "C" fn(
    *mut c_void,
    *const u32,
    usize,
    *const u32,
    usize,
    *const f64,
    usize,
    *mut f64,
    usize,
) -> c_int;

/// A co-simulation instance through either standard's C API.
pub enum Instance {
    Fmi2 {
        c: *mut c_void,
        set: Set2,
        get: Get2,
        step: unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int,
        derivative: Derivative2,
    },
    Fmi3 {
        c: *mut c_void,
        set: Set3,
        get: Get3,
        step: Step3,
        derivative: Derivative3,
    },
}

/// Steps of input values computed ahead (the motion's sines are not the FMU's cost); a run
/// longer than this starts the list again.
const PRECOMPUTED_STEPS: usize = 10_000;

/// An instance stepping through the six-axis motion.
pub struct Stepper {
    instance: Instance,
    time: f64,
    steps: usize,
    inputs: Vec<[f64; 24]>,
    input_refs: Vec<u32>,
    output_refs: Vec<u32>,
    outputs: Vec<f64>,
}

impl Stepper {
    /// An FMI 2 (`fmi3` false) or FMI 3 instance of `model`, initialized at t = 0, that reads
    /// `outputs` after each step.
    pub fn new(library: *mut c_void, model: Model, fmi3: bool, outputs: Vec<u32>) -> Stepper {
        let token = model.token();
        let name = CString::new("bench").unwrap();
        let input_refs = input_refs();
        let start = inputs(0.0);
        let instance = if fmi3 {
            instantiate3(library, &name, &token, &input_refs, &start)
        } else {
            instantiate2(library, &name, &token, &input_refs, &start)
        };
        let outputs_len = outputs.len();
        let inputs = (0..PRECOMPUTED_STEPS).map(|k| inputs(k as f64 * STEP)).collect();
        Stepper {
            instance,
            time: 0.0,
            steps: 0,
            inputs,
            input_refs,
            output_refs: outputs,
            outputs: vec![0.0; outputs_len],
        }
    }

    /// One step: set the inputs at the step's start, step, read the outputs.
    pub fn advance(&mut self) -> &[f64] {
        let inputs = &self.inputs[self.steps % PRECOMPUTED_STEPS];
        let (refs, outputs) = (&self.input_refs, &self.output_refs);
        unsafe {
            match self.instance {
                Instance::Fmi2 { c, set, get, step, .. } => {
                    assert_eq!(set(c, refs.as_ptr(), refs.len(), inputs.as_ptr()), 0);
                    assert_eq!(step(c, self.time, STEP, 1), 0);
                    assert_eq!(get(c, outputs.as_ptr(), outputs.len(), self.outputs.as_mut_ptr()), 0);
                }
                Instance::Fmi3 { c, set, get, step, .. } => {
                    let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
                    assert_eq!(set(c, refs.as_ptr(), refs.len(), inputs.as_ptr(), refs.len()), 0);
                    let status = step(c, self.time, STEP, true, &mut event, &mut terminate, &mut early, &mut last);
                    assert_eq!(status, 0);
                    let n = outputs.len();
                    assert_eq!(get(c, outputs.as_ptr(), n, self.outputs.as_mut_ptr(), n), 0);
                }
            }
        }
        self.steps += 1;
        self.time = self.steps as f64 * STEP;
        &self.outputs
    }
}

impl Stepper {
    /// The full Jacobian of the outputs read (`unknowns`) with respect to the 24 inputs, as an
    /// importer gets it: the next inputs set, then one directional derivative per input; with
    /// `outputs_first`, the outputs read in between.
    pub fn jacobian(&mut self, jacobian: &mut [f64], outputs_first: bool) {
        let Instance::Fmi2 { c, set, get, derivative, .. } = self.instance else {
            return self.jacobian3(jacobian, outputs_first);
        };
        let inputs = &self.inputs[self.steps % PRECOMPUTED_STEPS];
        self.steps += 1;
        let (refs, unknowns) = (&self.input_refs, &self.output_refs);
        unsafe {
            assert_eq!(set(c, refs.as_ptr(), refs.len(), inputs.as_ptr()), 0);
            if outputs_first {
                assert_eq!(get(c, unknowns.as_ptr(), unknowns.len(), self.outputs.as_mut_ptr()), 0);
            }
            for (known, column) in refs.iter().zip(jacobian.chunks_exact_mut(unknowns.len())) {
                let status = derivative(c, unknowns.as_ptr(), unknowns.len(), known, 1, &1.0, column.as_mut_ptr());
                assert_eq!(status, 0);
            }
        }
    }

    /// [`Stepper::jacobian`] through FMI 3.
    fn jacobian3(&mut self, jacobian: &mut [f64], outputs_first: bool) {
        let Instance::Fmi3 { c, set, get, derivative, .. } = self.instance else { unreachable!("an FMI 3 instance") };
        let inputs = &self.inputs[self.steps % PRECOMPUTED_STEPS];
        self.steps += 1;
        let (refs, unknowns, n) = (&self.input_refs, &self.output_refs, self.output_refs.len());
        unsafe {
            assert_eq!(set(c, refs.as_ptr(), refs.len(), inputs.as_ptr(), refs.len()), 0);
            if outputs_first {
                assert_eq!(get(c, unknowns.as_ptr(), n, self.outputs.as_mut_ptr(), n), 0);
            }
            for (known, column) in refs.iter().zip(jacobian.chunks_exact_mut(n)) {
                let status = derivative(c, unknowns.as_ptr(), n, known, 1, &1.0, 1, column.as_mut_ptr(), n);
                assert_eq!(status, 0);
            }
        }
    }
}

fn instantiate2(library: *mut c_void, name: &CString, token: &CString, refs: &[u32], start: &[f64]) -> Instance {
    type Instantiate = unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks,
        c_int,
        c_int,
    ) -> *mut c_void;
    let instantiate: Instantiate = symbol(library, "fmi2Instantiate");
    // Leaked: the FMU keeps the pointer for the instance's life.
    let callbacks = Box::leak(Box::new(Callbacks {
        logger: quiet2,
        allocate: std::ptr::null(),
        free: std::ptr::null(),
        step_finished: std::ptr::null(),
        environment: std::ptr::null_mut(),
    }));
    let c = unsafe { instantiate(name.as_ptr(), 1, token.as_ptr(), std::ptr::null(), callbacks, 0, 0) };
    assert!(!c.is_null());
    let setup: unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> c_int =
        symbol(library, "fmi2SetupExperiment");
    let enter: unsafe extern "C" fn(*mut c_void) -> c_int = symbol(library, "fmi2EnterInitializationMode");
    let exit: unsafe extern "C" fn(*mut c_void) -> c_int = symbol(library, "fmi2ExitInitializationMode");
    let set: Set2 = symbol(library, "fmi2SetReal");
    unsafe {
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(enter(c), 0);
        assert_eq!(set(c, refs.as_ptr(), refs.len(), start.as_ptr()), 0);
        assert_eq!(exit(c), 0);
    }
    Instance::Fmi2 {
        c,
        set,
        get: symbol(library, "fmi2GetReal"),
        step: symbol(library, "fmi2DoStep"),
        derivative: symbol(library, "fmi2GetDirectionalDerivative"),
    }
}

fn instantiate3(library: *mut c_void, name: &CString, token: &CString, refs: &[u32], start: &[f64]) -> Instance {
    type Instantiate = unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        bool,
        bool,
        bool,
        bool,
        *const u32,
        usize,
        *mut c_void,
        unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char),
        *const c_void,
    ) -> *mut c_void;
    let instantiate: Instantiate = symbol(library, "fmi3InstantiateCoSimulation");
    let c = unsafe {
        let (path, required, logger_environment) = (std::ptr::null(), std::ptr::null(), std::ptr::null_mut());
        let step_finished = std::ptr::null();
        let (visible, logging, event_mode, early_return) = (false, false, false, false);
        instantiate(
            name.as_ptr(),
            token.as_ptr(),
            path,
            visible,
            logging,
            event_mode,
            early_return,
            required,
            0,
            logger_environment,
            quiet3,
            step_finished,
        )
    };
    assert!(!c.is_null());
    let enter: unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> c_int =
        symbol(library, "fmi3EnterInitializationMode");
    let exit: unsafe extern "C" fn(*mut c_void) -> c_int = symbol(library, "fmi3ExitInitializationMode");
    let set: Set3 = symbol(library, "fmi3SetFloat64");
    unsafe {
        assert_eq!(enter(c, false, 0.0, 0.0, false, 0.0), 0);
        assert_eq!(set(c, refs.as_ptr(), refs.len(), start.as_ptr(), refs.len()), 0);
        assert_eq!(exit(c), 0);
    }
    let (get, step) = (symbol(library, "fmi3GetFloat64"), symbol(library, "fmi3DoStep"));
    Instance::Fmi3 { c, set, get, step, derivative: symbol(library, "fmi3GetDirectionalDerivative") }
}

/// The rigid FMU's 24 slider outputs, and `jacobian_condition` after them if `condition`.
pub fn rigid_outputs(condition: bool) -> Vec<u32> {
    let table = &rigid::TABLE;
    let sliders = table.range(Key::SliderPosition).start..table.range(Key::SliderForce).end;
    let condition = condition.then(|| table.range(Key::JacobianCondition)).into_iter().flatten();
    sliders.chain(condition).map(|i| i as u32).collect()
}

/// The elastic FMU's F1..F6 and six pose errors.
pub fn elastic_outputs() -> Vec<u32> {
    let table = &psu6_model::signals::elastic::TABLE;
    table.range(Key::SliderForce).chain(table.range(Key::PoseError)).map(|i| i as u32).collect()
}
