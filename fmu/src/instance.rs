//! What the FMI 2 and FMI 3 shims share: the instance (name, state, model, logger), the
//! per-function allowed-state masks, logging and the panic guard.

use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::model::{Model, Settable, Which};

/// Instance states as bits, so that a function's allowed states are one mask.
pub mod state {
    pub const INSTANTIATED: u32 = 1 << 0;
    pub const INITIALIZATION_MODE: u32 = 1 << 1;
    pub const EVENT_MODE: u32 = 1 << 2;
    pub const CONTINUOUS_TIME_MODE: u32 = 1 << 3;
    /// FMI 2 stepComplete, FMI 3 Step Mode.
    pub const STEP_MODE: u32 = 1 << 4;
    pub const TERMINATED: u32 = 1 << 5;

    pub const ANY: u32 =
        INSTANTIATED | INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | STEP_MODE | TERMINATED;
    /// Where values can be read.
    pub const READABLE: u32 = INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | STEP_MODE | TERMINATED;
    /// Where inputs can be set.
    pub const WRITABLE: u32 = INSTANTIATED | INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | STEP_MODE;

    pub fn name(state: u32) -> &'static str {
        match state {
            INSTANTIATED => "Instantiated",
            INITIALIZATION_MODE => "Initialization Mode",
            EVENT_MODE => "Event Mode",
            CONTINUOUS_TIME_MODE => "Continuous-Time Mode",
            STEP_MODE => "Step Mode",
            TERMINATED => "Terminated",
            _ => "unknown",
        }
    }
}

/// The status codes this FMU returns, the same in both versions (it never returns Fatal, nor FMI 2's Pending).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
}

impl Status {
    pub fn category(self) -> &'static str {
        match self {
            Status::Ok | Status::Discard => "logEvents",
            Status::Warning => "logStatusWarning",
            Status::Error => "logStatusError",
        }
    }
}

/// Sends a message to the importer's logger, whatever the FMI version.
pub trait Logger {
    fn log(&self, instance_name: &str, status: Status, category: &str, message: &str);
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    ModelExchange,
    CoSimulation,
}

/// One FMU instance. Everything it needs lives here: no global mutable state.
pub struct Instance<L: Logger> {
    pub name: String,
    pub interface: Interface,
    pub state: u32,
    pub model: Model,
    /// Debug (event) messages only when on; warnings and errors always.
    pub logging_on: bool,
    pub logger: L,
    /// The FMU states this instance allocated and has not freed: only these are accepted back,
    /// and freeing the instance frees them.
    snapshots: Vec<*mut Snapshot>,
    /// Where a derivative call's evaluation leaves its stroke notice, taken (and logged) at once:
    /// a field, not a local, so that the usual call, which evaluates nothing, only tests it.
    notice: Option<String>,
    /// Whether the CPU runs AVX, looked up when the instance is made: a short path's choice of
    /// build is then a load, with no call that would have it save registers.
    avx: bool,
}

impl<L: Logger> Drop for Instance<L> {
    fn drop(&mut self) {
        for snapshot in self.snapshots.drain(..) {
            // SAFETY: made by `Box::into_raw` in `store_snapshot` and not freed (it would have
            // left the list).
            drop(unsafe { Box::from_raw(snapshot) });
        }
    }
}

impl<L: Logger> Instance<L> {
    /// A new instance (the FMU reads no resources, so their location is not kept).
    pub fn new(name: String, which: Which, interface: Interface, logger: L, logging_on: bool) -> Self {
        Instance {
            name,
            interface,
            state: state::INSTANTIATED,
            model: Model::new(which),
            logging_on,
            logger,
            snapshots: Vec::new(),
            notice: None,
            avx: psu6_equations::kernel::avx(),
        }
    }

    /// The snapshot behind an FMU state pointer, if this instance made it and it is live.
    fn snapshot(&self, pointer: *mut c_void) -> Option<Snapshot> {
        let pointer = pointer as *mut Snapshot;
        // SAFETY: a pointer in the list is a live allocation of this instance.
        self.snapshots.contains(&pointer).then(|| unsafe { *pointer })
    }

    /// Stores `snapshot` in `*slot`: over the state it points to, or in a new one.
    fn store_snapshot(&mut self, function: &str, slot: &mut *mut c_void, snapshot: Snapshot) -> Status {
        if slot.is_null() {
            let pointer = Box::into_raw(Box::new(snapshot));
            self.snapshots.push(pointer);
            *slot = pointer as *mut c_void;
            return Status::Ok;
        }
        let pointer = *slot as *mut Snapshot;
        if !self.snapshots.contains(&pointer) {
            return self.error(&format!("{function}: FMUstate is not a state of this instance"));
        }
        // SAFETY: in the list, so a live allocation of this instance.
        unsafe { *pointer = snapshot };
        Status::Ok
    }

    pub fn log(&self, status: Status, message: &str) {
        if status == Status::Ok && !self.logging_on {
            return;
        }
        self.logger.log(&self.name, status, status.category(), message);
    }

    /// Logs and returns Error.
    pub fn error(&self, message: &str) -> Status {
        self.log(Status::Error, message);
        Status::Error
    }

    /// Ok, or Warning with the notice logged: a slider left its stroke in the evaluation that
    /// `function` made, whichever call brought the outputs up to date.
    #[inline]
    fn noticed(&mut self, function: &str) -> Status {
        if self.notice.is_none() {
            return Status::Ok;
        }
        self.log_pending_notice(function)
    }

    #[cold]
    #[inline(never)]
    fn log_pending_notice(&mut self, function: &str) -> Status {
        let notice = self.notice.take().unwrap_or_default();
        self.warn(function, &notice)
    }

    /// Logs `notice` as a Warning of `function`, and returns Warning.
    #[cold]
    fn warn(&self, function: &str, notice: &str) -> Status {
        self.log(Status::Warning, &format!("{function}: {notice}"));
        Status::Warning
    }

    /// Error unless the instance is in one of the states of `mask`. Inlined, the error out of
    /// line: every call checks it.
    #[inline]
    pub fn check_state(&self, function: &str, mask: u32) -> Result<(), Status> {
        if self.state & mask != 0 {
            Ok(())
        } else {
            Err(self.not_allowed(function))
        }
    }

    #[cold]
    #[inline(never)]
    fn not_allowed(&self, function: &str) -> Status {
        self.error(&format!("{function}: not allowed in {}", state::name(self.state)))
    }

    /// Brings the outputs up to date; Warning (logged, naming the input or chain) when the
    /// inputs have no valid solution.
    #[inline]
    pub fn evaluate(&mut self, function: &str) -> Status {
        // The usual read after a step: nothing to compute, no call.
        if self.model.up_to_date() {
            return if self.model.reachable() { Status::Ok } else { Status::Warning };
        }
        self.update_outputs(function)
    }

    #[inline(never)]
    fn update_outputs(&mut self, function: &str) -> Status {
        match self.model.update() {
            Err(message) => {
                self.log(Status::Warning, &format!("{function}: {message}; outputs keep their last valid values"));
            }
            Ok(Some(notice)) => return self.warn(function, &notice),
            Ok(None) => {}
        }
        if self.model.reachable() {
            Status::Ok
        } else {
            Status::Warning
        }
    }
}

/// Like [`call`] for the functions of one interface type only (checked first: the clearer
/// message).
/// # Safety
/// As [`call`].
pub unsafe fn call_for<L: Logger>(
    instance: *mut std::ffi::c_void,
    function: &str,
    mask: u32,
    interface: Interface,
    body: impl FnOnce(&mut Instance<L>) -> Status,
) -> std::ffi::c_int {
    unsafe {
        call(instance, function, state::ANY, |instance: &mut Instance<L>| {
            if instance.interface != interface {
                let kind = if interface == Interface::ModelExchange { "model exchange" } else { "co-simulation" };
                return instance.error(&format!("{function}: only for {kind} instances"));
            }
            match instance.check_state(function, mask) {
                Ok(()) => body(instance),
                Err(status) => status,
            }
        })
    }
}

/// A directional derivative as importers build a Jacobian, a column a call: every output in
/// order, one known, the derivatives current. Some(Ok) with `sensitivity` written where it is
/// one; None for any other call, which the general path then checks (and names what is wrong
/// in). Its checks of the lists and pointers cost more than the column itself.
///
/// Nothing here can panic, so it needs no guard.
/// # Safety
/// As [`call`]; each array NULL or of its length.
#[inline(always)]
pub unsafe fn current_column<L: Logger>(
    instance: *mut c_void,
    mask: u32,
    (unknowns, knowns): ((*const u32, usize), (*const u32, usize)),
    seed: (*const f64, usize),
    sensitivity: (*mut f64, usize),
) -> Option<std::ffi::c_int> {
    let instance = unsafe { (instance as *mut Instance<L>).as_ref() }?;
    if instance.state & mask == 0 || knowns.1 != 1 || seed.1 != 1 || sensitivity.1 != unknowns.1 {
        return None;
    }
    // The smallest address is 0 if any is NULL: fewer instructions than a test of each.
    let addresses = [unknowns.0.addr(), knowns.0.addr(), seed.0.addr(), sensitivity.0.addr()];
    if addresses.into_iter().min() == Some(0) {
        return None;
    }
    // SAFETY: non-NULL, so of their lengths.
    let column = instance
        .model
        .current_column(unsafe { std::slice::from_raw_parts(unknowns.0, unknowns.1) }, unsafe { *knowns.0 })?;
    // SAFETY: as long as the unknowns, which are 25.
    column.scaled_into(unsafe { *seed.0 }, unsafe { &mut *sensitivity.0.cast::<[f64; 25]>() });
    Some(Status::Ok as std::ffi::c_int)
}

/// Whether `instance` runs on a CPU with AVX (false for NULL).
/// # Safety
/// As [`call`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub unsafe fn runs_avx<L: Logger>(instance: *mut c_void) -> bool {
    unsafe { (instance as *const Instance<L>).as_ref() }.is_some_and(|instance| instance.avx)
}

/// Value references passed in, or the name of the argument that was NULL.
pub type References<'a> = Result<&'a [u32], &'static str>;

/// The body of an exported instance function: checks the pointer and the allowed states, and
/// catches panics (they become Error).
/// # Safety
/// `instance` is NULL or a live instance of this library with logger type `L`.
pub unsafe fn call<L: Logger>(
    instance: *mut std::ffi::c_void,
    function: &str,
    mask: u32,
    body: impl FnOnce(&mut Instance<L>) -> Status,
) -> std::ffi::c_int {
    guard(Status::Error as std::ffi::c_int, || {
        let Some(instance) = (unsafe { (instance as *mut Instance<L>).as_mut() }) else {
            return Status::Error as std::ffi::c_int;
        };
        match instance.check_state(function, mask) {
            Ok(()) => body(instance) as std::ffi::c_int,
            Err(status) => status as std::ffi::c_int,
        }
    })
}

impl<L: Logger> Instance<L> {
    /// `*Get*Real` / `fmi3GetFloat64`: reading an output brings the outputs up to date first.
    #[inline]
    pub fn get_reals(&mut self, function: &str, refs: Result<&[u32], &str>, out: Result<&mut [f64], &str>) -> Status {
        let (refs, out) = match (refs, out) {
            (Ok(refs), Ok(out)) => (refs, out),
            (Err(name), _) | (_, Err(name)) => return self.error(&format!("{function}: {name} is NULL")),
        };
        let status = if refs.iter().any(|&r| self.model.is_output(r)) { self.evaluate(function) } else { Status::Ok };
        match self.model.get_reals(refs, out) {
            Ok(()) => status,
            Err(e) => self.error(&format!("{function}: {e}")),
        }
    }

    /// `fmi2GetDirectionalDerivative`, `fmi3GetDirectionalDerivative` and (with `adjoint`)
    /// `fmi3GetAdjointDerivative`: `seed` has one value per known (per unknown for the
    /// adjoint), `sensitivity` one per unknown (per known).
    #[inline]
    pub fn derivative(
        &mut self,
        function: &str,
        (unknowns, knowns): (References, References),
        seed: Result<&[f64], &str>,
        sensitivity: Result<&mut [f64], &str>,
        adjoint: bool,
    ) -> Status {
        let (unknowns, knowns, seed, sensitivity) = match (unknowns, knowns, seed, sensitivity) {
            (Ok(u), Ok(k), Ok(s), Ok(out)) => (u, k, s, out),
            (Err(name), ..) | (_, Err(name), ..) | (_, _, Err(name), _) | (.., Err(name)) => {
                return self.error(&format!("{function}: {name} is NULL"))
            }
        };
        let (seeded, sensed) = if adjoint { (unknowns, knowns) } else { (knowns, unknowns) };
        if seed.len() != seeded.len() || sensitivity.len() != sensed.len() {
            return self.error(&format!(
                "{function}: {} seed and {} sensitivity values for {} unknowns and {} knowns",
                seed.len(),
                sensitivity.len(),
                unknowns.len(),
                knowns.len()
            ));
        }
        match self.model.derivative((unknowns, knowns), (seed, sensitivity), adjoint, &mut self.notice) {
            Ok(()) => self.noticed(function),
            // The evaluation may have succeeded, and left the stroke, before the error.
            Err(message) => {
                self.noticed(function);
                self.error(&format!("{function}: {message}"))
            }
        }
    }

    /// `*SetReal` / `fmi3SetFloat64`: parameters only before initialization is done.
    #[inline]
    pub fn set_reals(&mut self, function: &str, refs: Result<&[u32], &str>, values: Result<&[f64], &str>) -> Status {
        let (refs, values) = match (refs, values) {
            (Ok(refs), Ok(values)) => (refs, values),
            (Err(name), _) | (_, Err(name)) => return self.error(&format!("{function}: {name} is NULL")),
        };
        let settable = if self.state & (state::INSTANTIATED | state::INITIALIZATION_MODE) != 0 {
            Settable::InputsAndParameters
        } else {
            Settable::Inputs
        };
        match self.model.set_reals(refs, values, settable) {
            Ok(()) => Status::Ok,
            Err((r, e)) => {
                let name = self.model.variable_name(r);
                self.error(&format!("{function}: {e} ({name}) in {}", state::name(self.state)))
            }
        }
    }

    /// `*GetBoolean`: `store(i, value)` writes in the version's Boolean type.
    pub fn get_booleans(
        &mut self,
        function: &str,
        refs: Result<&[u32], &str>,
        mut store: impl FnMut(usize, bool),
    ) -> Status {
        let refs = match refs {
            Ok(refs) => refs,
            Err(name) => return self.error(&format!("{function}: {name} is NULL")),
        };
        let status = if refs.is_empty() { Status::Ok } else { self.evaluate(function) };
        for (i, &r) in refs.iter().enumerate() {
            match self.model.get_boolean(r) {
                Ok(x) => store(i, x),
                Err(e) => return self.error(&format!("{function}: {e}")),
            }
        }
        // Reading `reachable` is how an importer learns of an invalid state: no warning for it.
        if refs.iter().all(|&r| r == self.model.reachable_reference()) {
            Status::Ok
        } else {
            status
        }
    }

    /// Getters and setters of types without variables: any value reference is an error.
    pub fn no_variables_of_type(&self, function: &str, refs: Result<&[u32], &str>) -> Status {
        match refs {
            Err(name) => self.error(&format!("{function}: {name} is NULL")),
            Ok([]) => Status::Ok,
            Ok(refs) => self.error(&format!(
                "{function}: value reference {} ({}) is not of this type",
                refs[0],
                self.model.variable_name(refs[0])
            )),
        }
    }

    /// `*SetDebugLogging`: every category must be one of the modelDescription's.
    ///
    /// # Safety
    /// Each category is NULL or a NUL-terminated string.
    pub unsafe fn set_debug_logging(
        &mut self,
        function: &str,
        logging_on: bool,
        categories: Result<&[*const c_char], &str>,
    ) -> Status {
        let categories = match categories {
            Ok(categories) => categories,
            Err(name) => return self.error(&format!("{function}: {name} is NULL")),
        };
        for &category in categories {
            let category = unsafe { string_argument(category) }.unwrap_or_default();
            if !crate::facts::LOG_CATEGORIES.iter().any(|(known, _)| *known == category) {
                return self.error(&format!("{function}: unknown log category {category:?}"));
            }
        }
        self.logging_on = logging_on;
        Status::Ok
    }

    /// `*ExitInitializationMode`: parameters checked, outputs evaluated, then `next` state.
    pub fn exit_initialization(&mut self, function: &str, next: u32) -> Status {
        if let Err(message) = self.model.check_parameters() {
            return self.error(&format!("{function}: {message}"));
        }
        if let Err(message) = self.model.initialize() {
            return self.error(&format!("{function}: {message}"));
        }
        let status = self.evaluate(function);
        self.state = next;
        status
    }

    /// `*Reset`: start values, Instantiated.
    pub fn reset(&mut self) -> Status {
        self.model = Model::new(self.model.which());
        self.state = state::INSTANTIATED;
        Status::Ok
    }

    /// `*GetFMUstate`: a new snapshot, or the one `*slot` points to overwritten.
    ///
    /// # Safety
    /// The pointers are NULL or what the FMI functions pass: valid for the access named.
    pub unsafe fn save_state(&mut self, function: &str, slot: *mut *mut c_void) -> Status {
        let Some(slot) = (unsafe { slot.as_mut() }) else {
            return self.error(&format!("{function}: FMUstate is NULL"));
        };
        let snapshot = Snapshot { state: self.state, model: self.model };
        self.store_snapshot(function, slot, snapshot)
    }

    /// `*SetFMUstate`.
    ///
    /// # Safety
    /// The pointers are NULL or what the FMI functions pass: valid for the access named.
    pub unsafe fn restore_state(&mut self, function: &str, saved: *mut c_void) -> Status {
        if saved.is_null() {
            return self.error(&format!("{function}: FMUstate is NULL"));
        }
        match self.snapshot(saved) {
            None => self.error(&format!("{function}: FMUstate is not a state of this instance")),
            Some(snapshot) => {
                self.state = snapshot.state;
                self.model = snapshot.model;
                Status::Ok
            }
        }
    }

    /// `*FreeFMUstate`.
    ///
    /// # Safety
    /// The pointers are NULL or what the FMI functions pass: valid for the access named.
    pub unsafe fn free_state(&mut self, function: &str, slot: *mut *mut c_void) -> Status {
        let Some(slot) = (unsafe { slot.as_mut() }) else {
            return self.error(&format!("{function}: FMUstate is NULL"));
        };
        if slot.is_null() {
            return Status::Ok;
        }
        let pointer = *slot as *mut Snapshot;
        let Some(at) = self.snapshots.iter().position(|&p| p == pointer) else {
            return self.error(&format!("{function}: FMUstate is not a state of this instance"));
        };
        self.snapshots.swap_remove(at);
        // SAFETY: it was in the list, so it is a live allocation of this instance.
        drop(unsafe { Box::from_raw(pointer) });
        *slot = std::ptr::null_mut();
        Status::Ok
    }

    /// `*SerializedFMUstateSize`.
    ///
    /// # Safety
    /// The pointers are NULL or what the FMI functions pass: valid for the access named.
    pub unsafe fn serialized_size(&self, function: &str, size: *mut usize) -> Status {
        match unsafe { size.as_mut() } {
            None => self.error(&format!("{function}: size is NULL")),
            Some(size) => {
                *size = Snapshot::serialized_size(&self.model);
                Status::Ok
            }
        }
    }

    /// `*SerializeFMUstate`.
    ///
    /// # Safety
    /// The pointers are NULL or what the FMI functions pass: valid for the access named.
    pub unsafe fn serialize_state(&self, function: &str, saved: *mut c_void, bytes: *mut u8, size: usize) -> Status {
        if saved.is_null() {
            return self.error(&format!("{function}: FMUstate is NULL"));
        }
        let Some(snapshot) = self.snapshot(saved) else {
            return self.error(&format!("{function}: FMUstate is not a state of this instance"));
        };
        let expected = Snapshot::serialized_size(&self.model);
        if size != expected {
            return self.error(&format!("{function}: size is {size}, must be {expected}"));
        }
        match unsafe { slice_argument_mut(bytes, size, "serializedState[]") } {
            Err(name) => self.error(&format!("{function}: {name} is NULL")),
            Ok(out) => {
                out.copy_from_slice(&snapshot.serialize());
                Status::Ok
            }
        }
    }

    /// `*DeSerializeFMUstate`.
    ///
    /// # Safety
    /// The pointers are NULL or what the FMI functions pass: valid for the access named.
    pub unsafe fn deserialize_state(
        &mut self,
        function: &str,
        bytes: *const u8,
        size: usize,
        slot: *mut *mut c_void,
    ) -> Status {
        let data = match unsafe { slice_argument(bytes, size, "serializedState[]") } {
            Ok(data) => data,
            Err(name) => return self.error(&format!("{function}: {name} is NULL")),
        };
        let snapshot = match Snapshot::from_bytes(self.model.which(), data) {
            Ok(snapshot) => snapshot,
            Err(why) => return self.error(&format!("{function}: not a state of this FMU: {why}")),
        };
        let Some(slot) = (unsafe { slot.as_mut() }) else {
            return self.error(&format!("{function}: FMUstate is NULL"));
        };
        self.store_snapshot(function, slot, snapshot)
    }
}

/// Frees an instance made by `Box::into_raw` (NULL is ignored).
/// # Safety
/// `instance` is NULL or a pointer returned by this library's instantiate function, not yet freed.
pub unsafe fn free_instance<L: Logger>(instance: *mut c_void) {
    guard((), || {
        if !instance.is_null() {
            drop(unsafe { Box::from_raw(instance as *mut Instance<L>) });
        }
    })
}

/// A C string without interior NULs, for the loggers.
pub fn c_string(text: &str) -> std::ffi::CString {
    std::ffi::CString::new(text.replace('\0', " ")).expect("NULs were replaced")
}

/// The checks every instantiate function makes: a non-blank instance name and this library's
/// tokens (`what` names it: "GUID" or "instantiation token"). The name and the model the token
/// chooses, or None once logged why.
///
/// # Safety
/// `name` and `given` are NULL or NUL-terminated strings.
pub unsafe fn instantiation_name(
    logger: &impl Logger,
    function: &str,
    what: &str,
    name: *const c_char,
    given: *const c_char,
) -> Option<(String, Which)> {
    let name = unsafe { string_argument(name) }.unwrap_or_default();
    if name.trim().is_empty() {
        logger.log("?", Status::Error, "logStatusError", &format!("{function}: the instance name is missing or empty"));
        return None;
    }
    let given = unsafe { string_argument(given) };
    match given.as_deref().and_then(Which::of_token) {
        Some(which) => Some((name, which)),
        None => {
            let message = format!(
                "{function}: {what} {} does not match this FMU's {} (it was built for another rig or version)",
                given.as_deref().unwrap_or("NULL"),
                Which::Rigid.token()
            );
            logger.log(&name, Status::Error, "logStatusError", &message);
            None
        }
    }
}

/// Runs an exported function's body; a panic becomes `on_panic` and never unwinds into the host.
#[inline(always)]
pub fn guard<T>(on_panic: T, body: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(on_panic)
}

/// A C string argument, or None for NULL; invalid UTF-8 is replaced, never rejected.
///
/// # Safety
/// `text` is NULL or a NUL-terminated string.
pub unsafe fn string_argument(text: *const c_char) -> Option<String> {
    (!text.is_null()).then(|| unsafe { CStr::from_ptr(text) }.to_string_lossy().into_owned())
}

/// A slice from a C array of `n` elements; Err(name) for a NULL pointer with `n > 0`.
///
/// # Safety
/// `ptr` is NULL or points to `n` valid elements.
pub unsafe fn slice_argument<'a, T>(ptr: *const T, n: usize, name: &'static str) -> Result<&'a [T], &'static str> {
    match (ptr.is_null(), n) {
        (_, 0) => Ok(&[]),
        (true, _) => Err(name),
        (false, _) => Ok(unsafe { std::slice::from_raw_parts(ptr, n) }),
    }
}

/// A mutable slice from a C array of `n` elements; Err(name) for a NULL pointer with `n > 0`.
///
/// # Safety
/// `ptr` is NULL or points to `n` writable elements.
pub unsafe fn slice_argument_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    name: &'static str,
) -> Result<&'a mut [T], &'static str> {
    match (ptr.is_null(), n) {
        (_, 0) => Ok(&mut []),
        (true, _) => Err(name),
        (false, _) => Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) }),
    }
}

/// Checks a step and advances the model over it (see [`Model::step_to`]).
pub fn do_step<L: Logger>(instance: &mut Instance<L>, function: &str, current: f64, step: f64) -> Status {
    // Finite as `step · 0 = 0` (NaN for ±∞ and NaN), not `is_finite()`: with the `> 0` LLVM
    // makes that a chain of integer tests of the bits (30 instructions a step).
    if !(step > 0.0 && step * 0.0 == 0.0) {
        return instance
            .error(&format!("{function}: the communication step size must be positive and finite, got {step}"));
    }
    let end = current + step;
    if !end.is_finite() {
        return instance
            .error(&format!("{function}: the step from {current} by {step} ends at {end}, not a finite time"));
    }
    if end <= current {
        return instance.error(&format!(
            "{function}: the step size {step} is below the resolution of the time {current}: time would not advance"
        ));
    }
    let time = instance.model.time();
    let in_sync = (current - time).abs() <= 1e-9 * time.abs().max(1.0);
    if !in_sync {
        return instance.error(&format!(
            "{function}: the communication point {current} is not the FMU's time {time} (steps out of sync)"
        ));
    }
    if let Err(message) = instance.model.step_to(end) {
        return instance.error(&format!("{function}: {message}"));
    }
    instance.evaluate(function)
}

/// A saved FMU state: the instance state and the whole model.
#[derive(Clone, Copy)]
pub struct Snapshot {
    pub state: u32,
    pub model: Model,
}

impl Snapshot {
    pub fn serialized_size(model: &Model) -> usize {
        4 + model.serialized_size()
    }

    pub fn serialize(&self) -> Vec<u8> {
        let mut bytes = self.state.to_le_bytes().to_vec();
        bytes.extend(self.model.serialize());
        bytes
    }

    /// A state from its bytes, checked as values set through the API are; why not, otherwise.
    pub fn from_bytes(which: Which, bytes: &[u8]) -> Result<Snapshot, String> {
        let size = Self::serialized_size(&Model::new(which));
        if bytes.len() != size {
            return Err(format!("{} bytes, a state has {size}", bytes.len()));
        }
        let state = u32::from_le_bytes(bytes[..4].try_into().expect("four bytes"));
        if state & state::ANY == 0 || state.count_ones() != 1 {
            return Err(format!("unknown instance state {state:#x}"));
        }
        let model = Model::from_bytes(which, &bytes[4..])?;
        // Past initialization the parameters were checked; a state claiming so must pass too.
        if state & (state::INSTANTIATED | state::INITIALIZATION_MODE) == 0 {
            model.check_parameters()?;
        }
        Ok(Snapshot { state, model })
    }
}

/// The continuous-state functions of model exchange, the same in both versions.
impl<L: Logger> Instance<L> {
    /// Array arguments of the continuous-state functions: `n` must be the model's state count.
    fn check_state_count(&self, function: &str, n: usize) -> Result<(), Status> {
        let states = self.model.state_count();
        if n == states {
            Ok(())
        } else {
            Err(self.error(&format!("{function}: the FMU has {states} continuous states, got {n}")))
        }
    }

    /// `*SetTime`.
    pub fn set_time(&mut self, function: &str, time: f64) -> Status {
        if !time.is_finite() {
            return self.error(&format!("{function}: time {time} is not finite"));
        }
        self.model.set_time(time);
        Status::Ok
    }

    /// `*SetContinuousStates`.
    pub fn set_continuous_states(&mut self, function: &str, x: Result<&[f64], &str>, n: usize) -> Status {
        if let Err(status) = self.check_state_count(function, n) {
            return status;
        }
        match x {
            Err(name) => self.error(&format!("{function}: {name} is NULL")),
            Ok(x) => match self.model.set_states(x) {
                Ok(()) => Status::Ok,
                Err(message) => self.error(&format!("{function}: {message}")),
            },
        }
    }

    /// `fmi2GetDerivatives`, `fmi3GetContinuousStateDerivatives`.
    pub fn state_derivatives(&mut self, function: &str, dx: Result<&mut [f64], &str>, n: usize) -> Status {
        if let Err(status) = self.check_state_count(function, n) {
            return status;
        }
        match dx {
            Err(name) => self.error(&format!("{function}: {name} is NULL")),
            // No derivatives is no solution: the solver must not go on with stale ones.
            Ok(dx) => match self.model.derivatives(dx, &mut self.notice) {
                Ok(()) => self.noticed(function),
                Err(message) => {
                    self.noticed(function);
                    self.error(&format!("{function}: {message}"))
                }
            },
        }
    }

    /// `*GetContinuousStates` and (`nominals`) `*GetNominalsOfContinuousStates` (all 1).
    pub fn continuous_states(&self, function: &str, x: Result<&mut [f64], &str>, n: usize, nominals: bool) -> Status {
        if let Err(status) = self.check_state_count(function, n) {
            return status;
        }
        match x {
            Err(name) => self.error(&format!("{function}: {name} is NULL")),
            Ok(x) if nominals => {
                x.fill(1.0);
                Status::Ok
            }
            Ok(x) => {
                self.model.states(x);
                Status::Ok
            }
        }
    }

    /// `*GetEventIndicators`: there are none.
    pub fn event_indicators(&self, function: &str, n: usize) -> Status {
        if n == 0 {
            Status::Ok
        } else {
            self.error(&format!("{function}: the FMU has no event indicators, got {n}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Which;

    /// A logger whose messages panic: a panic from inside the library.
    struct Panicking;

    impl Logger for Panicking {
        fn log(&self, _: &str, _: Status, _: &str, message: &str) {
            panic!("the logger was called with {message:?}");
        }
    }

    #[test]
    fn a_panic_inside_an_exported_function_is_an_error_and_never_unwinds_out() {
        let mut instance = Instance::new("panics".into(), Which::Rigid, Interface::CoSimulation, Panicking, true);
        let pointer = &mut instance as *mut Instance<Panicking> as *mut c_void;
        // Silence the default hook's report of the expected panics.
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let from_the_body = unsafe { call::<Panicking>(pointer, "fmi2DoStep", state::ANY, |_| panic!("in the body")) };
        // Not allowed in this state: the error goes to the logger, which panics.
        let from_the_logger = unsafe { call::<Panicking>(pointer, "fmi2DoStep", state::STEP_MODE, |_| Status::Ok) };
        let fine = unsafe { call::<Panicking>(pointer, "fmi2DoStep", state::ANY, |_| Status::Discard) };
        std::panic::set_hook(hook);
        assert_eq!(from_the_body, Status::Error as std::ffi::c_int);
        assert_eq!(from_the_logger, Status::Error as std::ffi::c_int);
        assert_eq!(fine, Status::Discard as std::ffi::c_int);
    }
}
