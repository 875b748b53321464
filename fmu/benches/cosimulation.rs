//! Co-simulation steps through the C API of the built library, loaded as an importer loads an
//! FMU (dlopen): the elastic FMU over a six-axis motion at 1 ms steps, FMI 2 and FMI 3, setting
//! the 24 inputs and reading F1..F6 and the six pose errors each step.
//!
//! `cargo bench -p psu6-fmu`: criterion's time per step, then the real-time factor of each
//! from an interleaved run (target: at least 200× real time).

use std::ffi::{c_char, c_int, c_void, CString};
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, Criterion};
use psu6_model::signals::elastic::TABLE;
use psu6_model::signals::Key;

#[link(name = "dl")]
extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
}

const RTLD_NOW: c_int = 2;
const STEP: f64 = 1e-3;

/// The cdylib cargo built beside this benchmark.
fn library() -> *mut c_void {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let path = [deps.join("libpsu6_fmu.so"), deps.parent().unwrap().join("libpsu6_fmu.so")]
        .into_iter()
        .find(|p| p.exists())
        .expect("cargo builds the cdylib with the benchmark");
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

/// The inputs of the six-axis motion at t (no load), in table order.
fn inputs(t: f64) -> [f64; 24] {
    let motion = psu6_model::motion::sine6(3.0, 1.0, t);
    psu6_model::signals::rigid::inputs(&motion, &psu6_model::Wrench::default())
}

fn input_refs() -> Vec<u32> {
    (TABLE.range(Key::Pose).start..TABLE.range(Key::Load).end).map(|i| i as u32).collect()
}

fn output_refs() -> Vec<u32> {
    TABLE.range(Key::SliderForce).chain(TABLE.range(Key::PoseError)).map(|i| i as u32).collect()
}

type Set = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64) -> c_int;
type Get = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64) -> c_int;

/// An FMI 2 co-simulation instance of the elastic model.
struct Fmi2 {
    c: *mut c_void,
    set: Set,
    get: Get,
    step: unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int,
    time: f64,
}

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

fn token() -> CString {
    CString::new(psu6_fmu::facts::elastic_guid(psu6_equations::FINGERPRINT)).unwrap()
}

impl Fmi2 {
    fn new(library: *mut c_void) -> Fmi2 {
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
        let name = CString::new("bench").unwrap();
        let c = unsafe { instantiate(name.as_ptr(), 1, token().as_ptr(), std::ptr::null(), callbacks, 0, 0) };
        assert!(!c.is_null());
        let setup: unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> c_int =
            symbol(library, "fmi2SetupExperiment");
        let enter: unsafe extern "C" fn(*mut c_void) -> c_int = symbol(library, "fmi2EnterInitializationMode");
        let exit: unsafe extern "C" fn(*mut c_void) -> c_int = symbol(library, "fmi2ExitInitializationMode");
        let fmu = Fmi2 {
            c,
            set: symbol(library, "fmi2SetReal"),
            get: symbol(library, "fmi2GetReal"),
            step: symbol(library, "fmi2DoStep"),
            time: 0.0,
        };
        unsafe {
            assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!(enter(c), 0);
            let refs = input_refs();
            assert_eq!((fmu.set)(c, refs.as_ptr(), refs.len(), inputs(0.0).as_ptr()), 0);
            assert_eq!(exit(c), 0);
        }
        fmu
    }

    fn advance(&mut self, refs: &[u32], outputs: &[u32], values: &mut [f64]) {
        unsafe {
            assert_eq!((self.set)(self.c, refs.as_ptr(), refs.len(), inputs(self.time).as_ptr()), 0);
            assert_eq!((self.step)(self.c, self.time, STEP, 1), 0);
            assert_eq!((self.get)(self.c, outputs.as_ptr(), outputs.len(), values.as_mut_ptr()), 0);
        }
        self.time += STEP;
    }
}

/// An FMI 3 co-simulation instance of the elastic model.
struct Fmi3 {
    c: *mut c_void,
    set: unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> c_int,
    get: unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64, usize) -> c_int,
    #[allow(clippy::type_complexity)]
    step: unsafe extern "C" fn(*mut c_void, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> c_int,
    time: f64,
}

impl Fmi3 {
    fn new(library: *mut c_void) -> Fmi3 {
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
        let name = CString::new("bench").unwrap();
        let c = unsafe {
            instantiate(
                name.as_ptr(),
                token().as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                quiet3,
                std::ptr::null(),
            )
        };
        assert!(!c.is_null());
        let enter: unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> c_int =
            symbol(library, "fmi3EnterInitializationMode");
        let exit: unsafe extern "C" fn(*mut c_void) -> c_int = symbol(library, "fmi3ExitInitializationMode");
        let fmu = Fmi3 {
            c,
            set: symbol(library, "fmi3SetFloat64"),
            get: symbol(library, "fmi3GetFloat64"),
            step: symbol(library, "fmi3DoStep"),
            time: 0.0,
        };
        unsafe {
            assert_eq!(enter(c, false, 0.0, 0.0, false, 0.0), 0);
            let refs = input_refs();
            assert_eq!((fmu.set)(c, refs.as_ptr(), refs.len(), inputs(0.0).as_ptr(), refs.len()), 0);
            assert_eq!(exit(c), 0);
        }
        fmu
    }

    fn advance(&mut self, refs: &[u32], outputs: &[u32], values: &mut [f64]) {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        unsafe {
            assert_eq!((self.set)(self.c, refs.as_ptr(), refs.len(), inputs(self.time).as_ptr(), refs.len()), 0);
            let status = (self.step)(self.c, self.time, STEP, true, &mut event, &mut terminate, &mut early, &mut last);
            assert_eq!(status, 0);
            assert_eq!((self.get)(self.c, outputs.as_ptr(), outputs.len(), values.as_mut_ptr(), values.len()), 0);
        }
        self.time += STEP;
    }
}

fn bench(c: &mut Criterion) {
    let library = library();
    let (refs, outputs) = (input_refs(), output_refs());
    let mut values = vec![0.0; outputs.len()];
    let mut group = c.benchmark_group("elastic co-simulation step (1 ms, six-axis motion)");
    let mut fmi2 = Fmi2::new(library);
    group.bench_function("FMI 2", |b| b.iter(|| fmi2.advance(&refs, &outputs, black_box(&mut values))));
    let mut fmi3 = Fmi3::new(library);
    group.bench_function("FMI 3", |b| b.iter(|| fmi3.advance(&refs, &outputs, black_box(&mut values))));
    group.finish();
}

/// One simulated second of each, interleaved, eleven times: the median real-time factor.
fn real_time_factors() {
    let library = library();
    let (refs, outputs) = (input_refs(), output_refs());
    let mut values = vec![0.0; outputs.len()];
    let (mut two, mut three) = (Vec::new(), Vec::new());
    for _ in 0..11 {
        let mut fmu = Fmi2::new(library);
        let start = Instant::now();
        for _ in 0..1000 {
            fmu.advance(&refs, &outputs, &mut values);
        }
        two.push(1.0 / start.elapsed().as_secs_f64());
        let mut fmu = Fmi3::new(library);
        let start = Instant::now();
        for _ in 0..1000 {
            fmu.advance(&refs, &outputs, &mut values);
        }
        three.push(1.0 / start.elapsed().as_secs_f64());
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "real time: the elastic FMU runs the six-axis motion at 1 ms steps {:.0}x (FMI 2) and {:.0}x (FMI 3) faster than real time (target at least 200x)",
        median(&mut two),
        median(&mut three)
    );
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    real_time_factors();
}
