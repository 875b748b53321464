//! The FMI 2.0 C interface (co-simulation and model exchange): argument checks, the allowed-state
//! table, and calls into the model core. No mechanics here.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use std::ffi::{c_char, c_int, c_void};
use std::ptr::null_mut;

#[cfg(target_arch = "x86_64")]
use crate::instance::runs_avx;
use crate::instance::{
    c_string, call, call_for, current_column, do_step, free_instance, guard, instantiation_name, slice_argument,
    slice_argument_mut, state::*, Instance, Interface, Logger, Status,
};

type Component = *mut c_void;
type Fmi2Status = c_int;
type Fmi2Boolean = c_int;

/// `fmi2CallbackLogger`: printf-like, so messages are passed as the format with `%` escaped.
pub(crate) type LoggerCallback = unsafe extern "C" fn(
    environment: *mut c_void,
    instance_name: *const c_char,
    status: Fmi2Status,
    category: *const c_char,
    message: *const c_char,
    ...
);

#[repr(C)]
pub struct CallbackFunctions {
    logger: Option<LoggerCallback>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    component_environment: *mut c_void,
}

/// A co-simulation instance of `which` for tests, its log discarded.
#[cfg(test)]
pub(crate) fn instantiate_quietly(which: crate::model::Which, name: &str) -> Component {
    unsafe extern "C" fn quiet(_: *mut c_void, _: *const c_char, _: c_int, _: *const c_char, _: *const c_char) {}
    // The C logger is variadic; this one takes the fixed arguments, which is all it reads.
    type Fixed = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);
    let logger = unsafe { std::mem::transmute::<Fixed, LoggerCallback>(quiet) };
    // The instance keeps the logger and environment, not the callbacks' address.
    let callbacks = CallbackFunctions::with_logger(logger);
    let (name, token) = (std::ffi::CString::new(name).unwrap(), std::ffi::CString::new(which.token()).unwrap());
    let c = unsafe { fmi2Instantiate(name.as_ptr(), 1, token.as_ptr(), std::ptr::null(), &callbacks, 0, 0) };
    assert!(!c.is_null());
    c
}

#[cfg(test)]
impl CallbackFunctions {
    /// Callbacks with only a logger, for tests.
    pub(crate) fn with_logger(logger: LoggerCallback) -> CallbackFunctions {
        CallbackFunctions {
            logger: Some(logger),
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        }
    }
}

#[repr(C)]
pub struct EventInfo {
    new_discrete_states_needed: Fmi2Boolean,
    terminate_simulation: Fmi2Boolean,
    nominals_of_continuous_states_changed: Fmi2Boolean,
    values_of_continuous_states_changed: Fmi2Boolean,
    next_event_time_defined: Fmi2Boolean,
    next_event_time: f64,
}

/// The importer's logger callback and its environment pointer.
pub struct Logger2 {
    callback: LoggerCallback,
    environment: *mut c_void,
}

impl Logger for Logger2 {
    fn log(&self, instance_name: &str, status: Status, category: &str, message: &str) {
        let (name, category) = (c_string(instance_name), c_string(category));
        // The importer formats the message printf-style.
        let message = c_string(&message.replace('%', "%%"));
        unsafe {
            (self.callback)(self.environment, name.as_ptr(), status as c_int, category.as_ptr(), message.as_ptr())
        };
    }
}

type Instance2 = Instance<Logger2>;

// Allowed states per function, as in the standard's state machine.
const MASK_SET_DEBUG_LOGGING: u32 = ANY;
const MASK_SETUP_EXPERIMENT: u32 = INSTANTIATED;
const MASK_ENTER_INITIALIZATION_MODE: u32 = INSTANTIATED;
const MASK_EXIT_INITIALIZATION_MODE: u32 = INITIALIZATION_MODE;
const MASK_TERMINATE: u32 = EVENT_MODE | CONTINUOUS_TIME_MODE | STEP_MODE;
const MASK_RESET: u32 = ANY;
const MASK_GET: u32 = READABLE;
const MASK_SET_REAL: u32 = WRITABLE;
const MASK_SET_OTHER: u32 = INSTANTIATED | INITIALIZATION_MODE | EVENT_MODE | STEP_MODE;
const MASK_FMU_STATE: u32 = ANY;
const MASK_DIRECTIONAL_DERIVATIVE: u32 = READABLE;
const MASK_ENTER_EVENT_MODE: u32 = EVENT_MODE | CONTINUOUS_TIME_MODE;
const MASK_NEW_DISCRETE_STATES: u32 = EVENT_MODE;
const MASK_ENTER_CONTINUOUS_TIME_MODE: u32 = EVENT_MODE;
const MASK_COMPLETED_INTEGRATOR_STEP: u32 = CONTINUOUS_TIME_MODE;
const MASK_SET_TIME: u32 = EVENT_MODE | CONTINUOUS_TIME_MODE;
const MASK_SET_CONTINUOUS_STATES: u32 = CONTINUOUS_TIME_MODE;
const MASK_GET_EVENT_INDICATORS: u32 = INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED;
const MASK_GET_DERIVATIVES: u32 = EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED;
const MASK_GET_NOMINALS: u32 = INSTANTIATED | EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED;
const MASK_SET_REAL_INPUT_DERIVATIVES: u32 = INSTANTIATED | INITIALIZATION_MODE | STEP_MODE;
const MASK_GET_REAL_OUTPUT_DERIVATIVES: u32 = STEP_MODE | TERMINATED;
const MASK_DO_STEP: u32 = STEP_MODE;
const MASK_CANCEL_STEP: u32 = 0;
const MASK_GET_STATUS: u32 = STEP_MODE | TERMINATED;

/// Runs `body` on the instance behind `c` if its state is in `mask`, guarding against panics.
fn with(c: Component, function: &str, mask: u32, body: impl FnOnce(&mut Instance2) -> Status) -> Fmi2Status {
    unsafe { call(c, function, mask, body) }
}

/// Like [`with`] for the functions of one interface type only.
fn with_interface(
    c: Component,
    function: &str,
    mask: u32,
    interface: Interface,
    body: impl FnOnce(&mut Instance2) -> Status,
) -> Fmi2Status {
    unsafe { call_for(c, function, mask, interface, body) }
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    _resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Component {
    guard(null_mut(), || {
        let Some(functions) = (unsafe { functions.as_ref() }) else { return null_mut() };
        let Some(callback) = functions.logger else { return null_mut() };
        let logger = Logger2 { callback, environment: functions.component_environment };
        let Some((name, which)) =
            (unsafe { instantiation_name(&logger, "fmi2Instantiate", "GUID", instance_name, guid) })
        else {
            return null_mut();
        };
        let interface = match fmu_type {
            0 => Interface::ModelExchange,
            1 => Interface::CoSimulation,
            other => {
                logger.log(
                    &name,
                    Status::Error,
                    "logStatusError",
                    &format!("fmi2Instantiate: unknown fmuType {other}"),
                );
                return null_mut();
            }
        };
        let instance = Instance::new(name, which, interface, logger, logging_on != 0);
        instance.log(Status::Ok, "fmi2Instantiate: instantiated");
        Box::into_raw(Box::new(instance)) as Component
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    unsafe { free_instance::<Logger2>(c) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Component,
    logging_on: Fmi2Boolean,
    n_categories: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    with(c, "fmi2SetDebugLogging", MASK_SET_DEBUG_LOGGING, |instance| unsafe {
        instance.set_debug_logging(
            "fmi2SetDebugLogging",
            logging_on != 0,
            slice_argument(categories, n_categories, "categories[]"),
        )
    })
}

#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: Fmi2Boolean,
    _stop_time: f64,
) -> Fmi2Status {
    with(c, "fmi2SetupExperiment", MASK_SETUP_EXPERIMENT, |instance| {
        if !start_time.is_finite() {
            return instance.error(&format!("fmi2SetupExperiment: start time {start_time} is not finite"));
        }
        instance.model.start_at(start_time);
        Status::Ok
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Fmi2Status {
    with(c, "fmi2EnterInitializationMode", MASK_ENTER_INITIALIZATION_MODE, |instance| {
        instance.state = INITIALIZATION_MODE;
        Status::Ok
    })
}

#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Fmi2Status {
    with(c, "fmi2ExitInitializationMode", MASK_EXIT_INITIALIZATION_MODE, |instance| {
        let next = match instance.interface {
            Interface::ModelExchange => EVENT_MODE,
            Interface::CoSimulation => STEP_MODE,
        };
        instance.exit_initialization("fmi2ExitInitializationMode", next)
    })
}

#[no_mangle]
pub extern "C" fn fmi2Terminate(c: Component) -> Fmi2Status {
    with(c, "fmi2Terminate", MASK_TERMINATE, |instance| {
        instance.state = TERMINATED;
        Status::Ok
    })
}

#[no_mangle]
pub extern "C" fn fmi2Reset(c: Component) -> Fmi2Status {
    with(c, "fmi2Reset", MASK_RESET, |instance| instance.reset())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(c: Component, vr: *const u32, nvr: usize, value: *mut f64) -> Fmi2Status {
    with(c, "fmi2GetReal", MASK_GET, |instance| unsafe {
        instance.get_reals("fmi2GetReal", slice_argument(vr, nvr, "vr[]"), slice_argument_mut(value, nvr, "value[]"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(c: Component, vr: *const u32, nvr: usize, _value: *mut c_int) -> Fmi2Status {
    with(c, "fmi2GetInteger", MASK_GET, |i| {
        i.no_variables_of_type("fmi2GetInteger", unsafe { slice_argument(vr, nvr, "vr[]") })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Component,
    vr: *const u32,
    nvr: usize,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    with(c, "fmi2GetBoolean", MASK_GET, |instance| {
        let out = match unsafe { slice_argument_mut(value, nvr, "value[]") } {
            Ok(out) => out,
            Err(name) => return instance.error(&format!("fmi2GetBoolean: {name} is NULL")),
        };
        instance.get_booleans("fmi2GetBoolean", unsafe { slice_argument(vr, nvr, "vr[]") }, |i, x| {
            out[i] = Fmi2Boolean::from(x)
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Component,
    vr: *const u32,
    nvr: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    with(c, "fmi2GetString", MASK_GET, |i| {
        i.no_variables_of_type("fmi2GetString", unsafe { slice_argument(vr, nvr, "vr[]") })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(c: Component, vr: *const u32, nvr: usize, value: *const f64) -> Fmi2Status {
    with(c, "fmi2SetReal", MASK_SET_REAL, |instance| unsafe {
        instance.set_reals("fmi2SetReal", slice_argument(vr, nvr, "vr[]"), slice_argument(value, nvr, "value[]"))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(c: Component, vr: *const u32, nvr: usize, _value: *const c_int) -> Fmi2Status {
    with(c, "fmi2SetInteger", MASK_SET_OTHER, |i| {
        i.no_variables_of_type("fmi2SetInteger", unsafe { slice_argument(vr, nvr, "vr[]") })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Component,
    vr: *const u32,
    nvr: usize,
    _value: *const Fmi2Boolean,
) -> Fmi2Status {
    // `reachable`, the only Boolean, is an output.
    with(c, "fmi2SetBoolean", MASK_SET_OTHER, |i| {
        i.no_variables_of_type("fmi2SetBoolean", unsafe { slice_argument(vr, nvr, "vr[]") })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Component,
    vr: *const u32,
    nvr: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    with(c, "fmi2SetString", MASK_SET_OTHER, |i| {
        i.no_variables_of_type("fmi2SetString", unsafe { slice_argument(vr, nvr, "vr[]") })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, fmu_state: *mut *mut c_void) -> Fmi2Status {
    with(c, "fmi2GetFMUstate", MASK_FMU_STATE, |i| unsafe { i.save_state("fmi2GetFMUstate", fmu_state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, fmu_state: *mut c_void) -> Fmi2Status {
    with(c, "fmi2SetFMUstate", MASK_FMU_STATE, |i| unsafe { i.restore_state("fmi2SetFMUstate", fmu_state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, fmu_state: *mut *mut c_void) -> Fmi2Status {
    with(c, "fmi2FreeFMUstate", MASK_FMU_STATE, |i| unsafe { i.free_state("fmi2FreeFMUstate", fmu_state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    _fmu_state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    with(c, "fmi2SerializedFMUstateSize", MASK_FMU_STATE, |i| unsafe {
        i.serialized_size("fmi2SerializedFMUstateSize", size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    fmu_state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    with(c, "fmi2SerializeFMUstate", MASK_FMU_STATE, |i| {
        i.serialize_state("fmi2SerializeFMUstate", fmu_state, bytes as *mut u8, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    bytes: *const c_char,
    size: usize,
    fmu_state: *mut *mut c_void,
) -> Fmi2Status {
    with(c, "fmi2DeSerializeFMUstate", MASK_FMU_STATE, |i| unsafe {
        i.deserialize_state("fmi2DeSerializeFMUstate", bytes as *const u8, size, fmu_state)
    })
}

/// The arguments of `fmi2GetDirectionalDerivative` after the instance.
pub(crate) type DerivativeArguments = (*const u32, usize, *const u32, usize, *const f64, *mut f64);

/// `extern "C"` functions with `fmi2GetDirectionalDerivative`'s signature, each handing the
/// arguments after the instance, as one tuple, to its body: a call from one to another with
/// the same arguments is then a jump.
macro_rules! with_derivative_signature {
    ($($(#[$attribute:meta])* $visibility:vis fn $name:ident($c:ident, $arguments:ident) $body:block)*) => {$(
        $(#[$attribute])*
        $visibility unsafe extern "C" fn $name(
            $c: Component,
            unknowns: *const u32,
            n_unknowns: usize,
            knowns: *const u32,
            n_knowns: usize,
            dv_known: *const f64,
            dv_unknown: *mut f64,
        ) -> Fmi2Status {
            let $arguments: DerivativeArguments = (unknowns, n_unknowns, knowns, n_knowns, dv_known, dv_unknown);
            $body
        }
    )*};
}

with_derivative_signature! {
    #[no_mangle]
    pub fn fmi2GetDirectionalDerivative(c, arguments) {
        // With AVX where the CPU has it: a column is then scaled by 32-byte moves.
        #[cfg(target_arch = "x86_64")]
        if unsafe { runs_avx::<Logger2>(c) } {
            let (unknowns, n_unknowns, knowns, n_knowns, dv_known, dv_unknown) = arguments;
            // SAFETY: the CPU has AVX.
            return unsafe { directional_derivative_avx(c, unknowns, n_unknowns, knowns, n_knowns, dv_known, dv_unknown) };
        }
        unsafe { directional_derivative(c, arguments) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn directional_derivative_avx(c, arguments) {
        unsafe { directional_derivative(c, arguments) }
    }
}

/// A column of the outputs' Jacobian by the short path; any other call checked. The baseline
/// build, which a test calls on a CPU with AVX too.
#[inline(always)]
pub(crate) unsafe fn directional_derivative(c: Component, arguments: DerivativeArguments) -> Fmi2Status {
    let (unknowns, n_unknowns, knowns, n_knowns, dv_known, dv_unknown) = arguments;
    let lists = ((unknowns, n_unknowns), (knowns, n_knowns));
    let (seed, sensitivity) = ((dv_known, n_knowns), (dv_unknown, n_unknowns));
    if let Some(status) = unsafe { current_column::<Logger2>(c, MASK_DIRECTIONAL_DERIVATIVE, lists, seed, sensitivity) }
    {
        return status;
    }
    unsafe { checked_directional_derivative(c, lists.0, lists.1, dv_known, dv_unknown) }
}

/// Out of line, so that the short path saves no registers for it.
#[inline(never)]
unsafe fn checked_directional_derivative(
    c: Component,
    (unknowns, n_unknowns): (*const u32, usize),
    (knowns, n_knowns): (*const u32, usize),
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> Fmi2Status {
    with(c, "fmi2GetDirectionalDerivative", MASK_DIRECTIONAL_DERIVATIVE, |instance| unsafe {
        instance.derivative(
            "fmi2GetDirectionalDerivative",
            (slice_argument(unknowns, n_unknowns, "vUnknown_ref[]"), slice_argument(knowns, n_knowns, "vKnown_ref[]")),
            slice_argument(dv_known, n_knowns, "dvKnown[]"),
            slice_argument_mut(dv_unknown, n_unknowns, "dvUnknown[]"),
            false,
        )
    })
}

// ---- Model exchange ----

#[no_mangle]
pub extern "C" fn fmi2EnterEventMode(c: Component) -> Fmi2Status {
    with_interface(c, "fmi2EnterEventMode", MASK_ENTER_EVENT_MODE, Interface::ModelExchange, |instance| {
        instance.state = EVENT_MODE;
        Status::Ok
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: Component, event_info: *mut EventInfo) -> Fmi2Status {
    with_interface(c, "fmi2NewDiscreteStates", MASK_NEW_DISCRETE_STATES, Interface::ModelExchange, |instance| {
        match unsafe { event_info.as_mut() } {
            None => instance.error("fmi2NewDiscreteStates: eventInfo is NULL"),
            Some(info) => {
                *info = EventInfo {
                    new_discrete_states_needed: 0,
                    terminate_simulation: 0,
                    nominals_of_continuous_states_changed: 0,
                    values_of_continuous_states_changed: 0,
                    next_event_time_defined: 0,
                    next_event_time: 0.0,
                };
                Status::Ok
            }
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2EnterContinuousTimeMode(c: Component) -> Fmi2Status {
    with_interface(
        c,
        "fmi2EnterContinuousTimeMode",
        MASK_ENTER_CONTINUOUS_TIME_MODE,
        Interface::ModelExchange,
        |instance| {
            instance.state = CONTINUOUS_TIME_MODE;
            Status::Ok
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: Component,
    _no_set_fmu_state_prior: Fmi2Boolean,
    enter_event_mode: *mut Fmi2Boolean,
    terminate_simulation: *mut Fmi2Boolean,
) -> Fmi2Status {
    with_interface(
        c,
        "fmi2CompletedIntegratorStep",
        MASK_COMPLETED_INTEGRATOR_STEP,
        Interface::ModelExchange,
        |instance| match unsafe { (enter_event_mode.as_mut(), terminate_simulation.as_mut()) } {
            (Some(enter), Some(terminate)) => {
                *enter = 0;
                *terminate = 0;
                Status::Ok
            }
            _ => instance.error("fmi2CompletedIntegratorStep: enterEventMode or terminateSimulation is NULL"),
        },
    )
}

#[no_mangle]
pub extern "C" fn fmi2SetTime(c: Component, time: f64) -> Fmi2Status {
    with_interface(c, "fmi2SetTime", MASK_SET_TIME, Interface::ModelExchange, |i| i.set_time("fmi2SetTime", time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: Component, x: *const f64, nx: usize) -> Fmi2Status {
    let function = "fmi2SetContinuousStates";
    with_interface(c, function, MASK_SET_CONTINUOUS_STATES, Interface::ModelExchange, |i| unsafe {
        i.set_continuous_states(function, slice_argument(x, nx, "x[]"), nx)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: Component, derivatives: *mut f64, nx: usize) -> Fmi2Status {
    let function = "fmi2GetDerivatives";
    with_interface(c, function, MASK_GET_DERIVATIVES, Interface::ModelExchange, |i| unsafe {
        i.state_derivatives(function, slice_argument_mut(derivatives, nx, "derivatives[]"), nx)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(c: Component, _indicators: *mut f64, ni: usize) -> Fmi2Status {
    let function = "fmi2GetEventIndicators";
    with_interface(c, function, MASK_GET_EVENT_INDICATORS, Interface::ModelExchange, |i| {
        i.event_indicators(function, ni)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: Component, x: *mut f64, nx: usize) -> Fmi2Status {
    let function = "fmi2GetContinuousStates";
    with_interface(c, function, MASK_GET_EVENT_INDICATORS, Interface::ModelExchange, |i| unsafe {
        i.continuous_states(function, slice_argument_mut(x, nx, "x[]"), nx, false)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: Component, x: *mut f64, nx: usize) -> Fmi2Status {
    let function = "fmi2GetNominalsOfContinuousStates";
    with_interface(c, function, MASK_GET_NOMINALS, Interface::ModelExchange, |i| unsafe {
        i.continuous_states(function, slice_argument_mut(x, nx, "x_nominal[]"), nx, true)
    })
}

// ---- Co-simulation ----

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Component,
    _vr: *const u32,
    nvr: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    with_interface(c, "fmi2SetRealInputDerivatives", MASK_SET_REAL_INPUT_DERIVATIVES, Interface::CoSimulation, |i| {
        if nvr == 0 {
            Status::Ok
        } else {
            i.error("fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)")
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Component,
    _vr: *const u32,
    nvr: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    with_interface(c, "fmi2GetRealOutputDerivatives", MASK_GET_REAL_OUTPUT_DERIVATIVES, Interface::CoSimulation, |i| {
        if nvr == 0 {
            Status::Ok
        } else {
            i.error("fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)")
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi2DoStep(
    c: Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    with_interface(c, "fmi2DoStep", MASK_DO_STEP, Interface::CoSimulation, |instance| {
        do_step(instance, "fmi2DoStep", current_communication_point, communication_step_size)
    })
}

#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: Component) -> Fmi2Status {
    with_interface(c, "fmi2CancelStep", MASK_CANCEL_STEP, Interface::CoSimulation, |_| Status::Ok)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: Component, kind: c_int, value: *mut Fmi2Status) -> Fmi2Status {
    with_interface(c, "fmi2GetStatus", MASK_GET_STATUS, Interface::CoSimulation, |instance| {
        match (kind, unsafe { value.as_mut() }) {
            (_, None) => instance.error("fmi2GetStatus: value is NULL"),
            // fmi2DoStepStatus: steps complete synchronously.
            (0, Some(v)) => {
                *v = Status::Ok as c_int;
                Status::Ok
            }
            _ => Status::Discard,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: c_int, value: *mut f64) -> Fmi2Status {
    with_interface(c, "fmi2GetRealStatus", MASK_GET_STATUS, Interface::CoSimulation, |instance| {
        match (kind, unsafe { value.as_mut() }) {
            (_, None) => instance.error("fmi2GetRealStatus: value is NULL"),
            // fmi2LastSuccessfulTime
            (2, Some(v)) => {
                *v = instance.model.time();
                Status::Ok
            }
            _ => Status::Discard,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: Component, _kind: c_int, _value: *mut c_int) -> Fmi2Status {
    with_interface(c, "fmi2GetIntegerStatus", MASK_GET_STATUS, Interface::CoSimulation, |_| Status::Discard)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Component, kind: c_int, value: *mut Fmi2Boolean) -> Fmi2Status {
    with_interface(c, "fmi2GetBooleanStatus", MASK_GET_STATUS, Interface::CoSimulation, |instance| {
        match (kind, unsafe { value.as_mut() }) {
            (_, None) => instance.error("fmi2GetBooleanStatus: value is NULL"),
            // fmi2Terminated: the FMU never asks to stop.
            (3, Some(v)) => {
                *v = 0;
                Status::Ok
            }
            _ => Status::Discard,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: Component, _kind: c_int, _value: *mut *const c_char) -> Fmi2Status {
    with_interface(c, "fmi2GetStringStatus", MASK_GET_STATUS, Interface::CoSimulation, |_| Status::Discard)
}
