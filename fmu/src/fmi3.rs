//! The FMI 3.0 C interface, model exchange and co-simulation: argument checks, the
//! allowed-state table and calls into the model core. Every function of the standard is
//! exported (importers resolve them all); those of clocks, scheduled execution and
//! co-simulation's event mode return Error with a message.

#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{c_char, c_int, c_void};
use std::ptr::null_mut;

#[cfg(target_arch = "x86_64")]
use crate::instance::runs_avx;
use crate::instance::{
    c_string, call, call_for, current_column, do_step, free_instance, guard, instantiation_name, slice_argument,
    slice_argument_mut, state::*, Instance, Interface, Logger, Status,
};

type Fmi3Instance = *mut c_void;
type Fmi3Status = c_int;
type LogMessage =
    unsafe extern "C" fn(environment: *mut c_void, status: Fmi3Status, category: *const c_char, message: *const c_char);
type IntermediateUpdate = unsafe extern "C" fn(*mut c_void, f64, bool, bool, bool, bool, *mut bool, *mut f64);

/// `logMessage` may be NULL: then nothing is logged.
pub struct Logger3 {
    callback: Option<LogMessage>,
    environment: *mut c_void,
}

impl Logger for Logger3 {
    fn log(&self, instance_name: &str, status: Status, category: &str, message: &str) {
        if let Some(callback) = self.callback {
            // FMI 3 passes no instance name: it leads the message.
            let (category, message) = (c_string(category), c_string(&format!("{instance_name}: {message}")));
            unsafe { callback(self.environment, status as c_int, category.as_ptr(), message.as_ptr()) };
        }
    }
}

type Instance3 = Instance<Logger3>;

/// A co-simulation instance of `which`'s model whose log goes nowhere, for tests.
#[cfg(test)]
pub(crate) fn instantiate_quietly(which: crate::model::Which, name: &str) -> Fmi3Instance {
    unsafe extern "C" fn quiet(_: *mut c_void, _: c_int, _: *const c_char, _: *const c_char) {}
    let (name, token) = (std::ffi::CString::new(name).unwrap(), std::ffi::CString::new(which.token()).unwrap());
    let (resources, environment, no_intermediate_update) = (std::ptr::null(), std::ptr::null_mut(), None);
    let instance = unsafe {
        fmi3InstantiateCoSimulation(
            name.as_ptr(),
            token.as_ptr(),
            resources,
            false,
            false,
            false,
            false,
            std::ptr::null(),
            0,
            environment,
            Some(quiet),
            no_intermediate_update,
        )
    };
    assert!(!instance.is_null());
    instance
}

const MASK_SET_DEBUG_LOGGING: u32 = ANY;
const MASK_ENTER_INITIALIZATION_MODE: u32 = INSTANTIATED;
const MASK_EXIT_INITIALIZATION_MODE: u32 = INITIALIZATION_MODE;
const MASK_TERMINATE: u32 = EVENT_MODE | CONTINUOUS_TIME_MODE | STEP_MODE;
const MASK_RESET: u32 = ANY;
const MASK_GET: u32 = INSTANTIATED | READABLE;
const MASK_SET: u32 = INSTANTIATED | INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | STEP_MODE;
const MASK_FMU_STATE: u32 = ANY;
const MASK_DO_STEP: u32 = STEP_MODE;
const MASK_DERIVATIVES: u32 = READABLE;
const MASK_ENTER_EVENT_MODE: u32 = CONTINUOUS_TIME_MODE;
const MASK_UPDATE_DISCRETE_STATES: u32 = EVENT_MODE;
const MASK_EVALUATE_DISCRETE_STATES: u32 = INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE;
const MASK_ENTER_CONTINUOUS_TIME_MODE: u32 = EVENT_MODE;
const MASK_COMPLETED_INTEGRATOR_STEP: u32 = CONTINUOUS_TIME_MODE;
const MASK_SET_TIME: u32 = EVENT_MODE | CONTINUOUS_TIME_MODE;
const MASK_SET_CONTINUOUS_STATES: u32 = CONTINUOUS_TIME_MODE;
const MASK_GET_DERIVATIVES: u32 = EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED;
const MASK_GET_STATES: u32 = INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED;
const MASK_GET_NOMINALS: u32 = INSTANTIATED | EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED;

fn with(instance: Fmi3Instance, function: &str, mask: u32, body: impl FnOnce(&mut Instance3) -> Status) -> Fmi3Status {
    unsafe { call(instance, function, mask, body) }
}

/// Like [`with`] for the functions of one interface type only.
fn with_interface(
    instance: Fmi3Instance,
    function: &str,
    mask: u32,
    interface: Interface,
    body: impl FnOnce(&mut Instance3) -> Status,
) -> Fmi3Status {
    unsafe { call_for(instance, function, mask, interface, body) }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: Fmi3Instance,
    logging_on: bool,
    n_categories: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    with(instance, "fmi3SetDebugLogging", MASK_SET_DEBUG_LOGGING, |instance| unsafe {
        instance.set_debug_logging(
            "fmi3SetDebugLogging",
            logging_on,
            slice_argument(categories, n_categories, "categories[]"),
        )
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    environment: *mut c_void,
    log_message: Option<LogMessage>,
) -> Fmi3Instance {
    guard(null_mut(), || {
        let logger = Logger3 { callback: log_message, environment };
        let function = "fmi3InstantiateModelExchange";
        let Some((name, which)) = (unsafe {
            instantiation_name(&logger, function, "instantiation token", instance_name, instantiation_token)
        }) else {
            return null_mut();
        };
        let instance = Instance::new(name, which, Interface::ModelExchange, logger, logging_on);
        instance.log(Status::Ok, "fmi3InstantiateModelExchange: instantiated");
        Box::into_raw(Box::new(instance)) as Fmi3Instance
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    environment: *mut c_void,
    log_message: Option<LogMessage>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> Fmi3Instance {
    not_provided(
        log_message,
        environment,
        "fmi3InstantiateScheduledExecution: not provided (model exchange and co-simulation are)",
    )
}

fn not_provided(log_message: Option<LogMessage>, environment: *mut c_void, message: &str) -> Fmi3Instance {
    guard(null_mut(), || {
        Logger3 { callback: log_message, environment }.log("?", Status::Error, "logStatusError", message);
        null_mut()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    environment: *mut c_void,
    log_message: Option<LogMessage>,
    _intermediate_update: Option<IntermediateUpdate>,
) -> Fmi3Instance {
    guard(null_mut(), || {
        let logger = Logger3 { callback: log_message, environment };
        let function = "fmi3InstantiateCoSimulation";
        let Some((name, which)) = (unsafe {
            instantiation_name(&logger, function, "instantiation token", instance_name, instantiation_token)
        }) else {
            return null_mut();
        };
        if event_mode_used {
            logger.log(
                &name,
                Status::Error,
                "logStatusError",
                "fmi3InstantiateCoSimulation: event mode is not supported (hasEventMode=false)",
            );
            return null_mut();
        }
        let instance = Instance::new(name, which, Interface::CoSimulation, logger, logging_on);
        instance.log(Status::Ok, "fmi3InstantiateCoSimulation: instantiated");
        Box::into_raw(Box::new(instance)) as Fmi3Instance
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: Fmi3Instance) {
    unsafe { free_instance::<Logger3>(instance) }
}

#[no_mangle]
pub extern "C" fn fmi3EnterInitializationMode(
    instance: Fmi3Instance,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> Fmi3Status {
    with(instance, "fmi3EnterInitializationMode", MASK_ENTER_INITIALIZATION_MODE, |instance| {
        if !start_time.is_finite() {
            return instance.error(&format!("fmi3EnterInitializationMode: start time {start_time} is not finite"));
        }
        instance.model.start_at(start_time);
        instance.state = INITIALIZATION_MODE;
        Status::Ok
    })
}

#[no_mangle]
pub extern "C" fn fmi3ExitInitializationMode(instance: Fmi3Instance) -> Fmi3Status {
    with(instance, "fmi3ExitInitializationMode", MASK_EXIT_INITIALIZATION_MODE, |instance| {
        // Model exchange goes on in Event Mode, co-simulation (without event mode) in Step Mode.
        let next = if instance.interface == Interface::ModelExchange { EVENT_MODE } else { STEP_MODE };
        instance.exit_initialization("fmi3ExitInitializationMode", next)
    })
}

#[no_mangle]
pub extern "C" fn fmi3EnterEventMode(instance: Fmi3Instance) -> Fmi3Status {
    with_interface(instance, "fmi3EnterEventMode", MASK_ENTER_EVENT_MODE, Interface::ModelExchange, |instance| {
        instance.state = EVENT_MODE;
        Status::Ok
    })
}

// ---- Model exchange ----

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: Fmi3Instance,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> Fmi3Status {
    let function = "fmi3UpdateDiscreteStates";
    with_interface(instance, function, MASK_UPDATE_DISCRETE_STATES, Interface::ModelExchange, |instance| {
        // No discrete states, no events: nothing changes.
        let flags = [
            discrete_states_need_update,
            terminate_simulation,
            nominals_changed,
            values_changed,
            next_event_time_defined,
        ];
        if flags.iter().any(|f| f.is_null()) || next_event_time.is_null() {
            return instance.error(&format!("{function}: an output argument is NULL"));
        }
        unsafe {
            for flag in flags {
                *flag = false;
            }
            *next_event_time = 0.0;
        }
        Status::Ok
    })
}

#[no_mangle]
pub extern "C" fn fmi3EvaluateDiscreteStates(instance: Fmi3Instance) -> Fmi3Status {
    with_interface(
        instance,
        "fmi3EvaluateDiscreteStates",
        MASK_EVALUATE_DISCRETE_STATES,
        Interface::ModelExchange,
        |_| Status::Ok,
    )
}

#[no_mangle]
pub extern "C" fn fmi3EnterContinuousTimeMode(instance: Fmi3Instance) -> Fmi3Status {
    let function = "fmi3EnterContinuousTimeMode";
    with_interface(instance, function, MASK_ENTER_CONTINUOUS_TIME_MODE, Interface::ModelExchange, |instance| {
        instance.state = CONTINUOUS_TIME_MODE;
        Status::Ok
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    instance: Fmi3Instance,
    _no_set_fmu_state_prior: bool,
    enter_event_mode: *mut bool,
    terminate_simulation: *mut bool,
) -> Fmi3Status {
    let function = "fmi3CompletedIntegratorStep";
    with_interface(instance, function, MASK_COMPLETED_INTEGRATOR_STEP, Interface::ModelExchange, |instance| {
        match unsafe { (enter_event_mode.as_mut(), terminate_simulation.as_mut()) } {
            (Some(enter), Some(terminate)) => {
                (*enter, *terminate) = (false, false);
                Status::Ok
            }
            _ => instance.error(&format!("{function}: enterEventMode or terminateSimulation is NULL")),
        }
    })
}

#[no_mangle]
pub extern "C" fn fmi3SetTime(instance: Fmi3Instance, time: f64) -> Fmi3Status {
    with_interface(instance, "fmi3SetTime", MASK_SET_TIME, Interface::ModelExchange, |i| {
        i.set_time("fmi3SetTime", time)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(instance: Fmi3Instance, x: *const f64, nx: usize) -> Fmi3Status {
    let function = "fmi3SetContinuousStates";
    with_interface(instance, function, MASK_SET_CONTINUOUS_STATES, Interface::ModelExchange, |i| unsafe {
        i.set_continuous_states(function, slice_argument(x, nx, "continuousStates[]"), nx)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    instance: Fmi3Instance,
    dx: *mut f64,
    nx: usize,
) -> Fmi3Status {
    let function = "fmi3GetContinuousStateDerivatives";
    with_interface(instance, function, MASK_GET_DERIVATIVES, Interface::ModelExchange, |i| unsafe {
        i.state_derivatives(function, slice_argument_mut(dx, nx, "derivatives[]"), nx)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(
    instance: Fmi3Instance,
    _indicators: *mut f64,
    ni: usize,
) -> Fmi3Status {
    let function = "fmi3GetEventIndicators";
    with_interface(instance, function, MASK_GET_STATES, Interface::ModelExchange, |i| i.event_indicators(function, ni))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(instance: Fmi3Instance, x: *mut f64, nx: usize) -> Fmi3Status {
    let function = "fmi3GetContinuousStates";
    with_interface(instance, function, MASK_GET_STATES, Interface::ModelExchange, |i| unsafe {
        i.continuous_states(function, slice_argument_mut(x, nx, "continuousStates[]"), nx, false)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    instance: Fmi3Instance,
    x: *mut f64,
    nx: usize,
) -> Fmi3Status {
    let function = "fmi3GetNominalsOfContinuousStates";
    with_interface(instance, function, MASK_GET_NOMINALS, Interface::ModelExchange, |i| unsafe {
        i.continuous_states(function, slice_argument_mut(x, nx, "nominals[]"), nx, true)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(instance: Fmi3Instance, n: *mut usize) -> Fmi3Status {
    count(instance, "fmi3GetNumberOfEventIndicators", n, |_| 0)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(instance: Fmi3Instance, n: *mut usize) -> Fmi3Status {
    count(instance, "fmi3GetNumberOfContinuousStates", n, |i| i.model.state_count())
}

fn count(instance: Fmi3Instance, function: &str, n: *mut usize, value: impl Fn(&Instance3) -> usize) -> Fmi3Status {
    with_interface(instance, function, ANY, Interface::ModelExchange, |i| match unsafe { n.as_mut() } {
        Some(n) => {
            *n = value(i);
            Status::Ok
        }
        None => i.error(&format!("{function}: the count's pointer is NULL")),
    })
}

#[no_mangle]
pub extern "C" fn fmi3Terminate(instance: Fmi3Instance) -> Fmi3Status {
    with(instance, "fmi3Terminate", MASK_TERMINATE, |instance| {
        instance.state = TERMINATED;
        Status::Ok
    })
}

#[no_mangle]
pub extern "C" fn fmi3Reset(instance: Fmi3Instance) -> Fmi3Status {
    with(instance, "fmi3Reset", MASK_RESET, |instance| instance.reset())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    with(instance, "fmi3GetFloat64", MASK_GET, |instance| match scalars(instance, "fmi3GetFloat64", nvr, n_values) {
        Err(status) => status,
        Ok(()) => unsafe {
            instance.get_reals(
                "fmi3GetFloat64",
                slice_argument(vr, nvr, "valueReferences[]"),
                slice_argument_mut(values, nvr, "values[]"),
            )
        },
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    with(instance, "fmi3SetFloat64", MASK_SET, |instance| match scalars(instance, "fmi3SetFloat64", nvr, n_values) {
        Err(status) => status,
        Ok(()) => unsafe {
            instance.set_reals(
                "fmi3SetFloat64",
                slice_argument(vr, nvr, "valueReferences[]"),
                slice_argument(values, nvr, "values[]"),
            )
        },
    })
}

/// Every variable is a scalar: as many values as value references. Inlined, the error out of
/// line: every Get and Set checks it.
#[inline]
fn scalars(instance: &Instance3, function: &str, nvr: usize, n_values: usize) -> Result<(), Status> {
    if n_values == nvr {
        Ok(())
    } else {
        Err(not_scalars(instance, function, nvr, n_values))
    }
}

#[cold]
#[inline(never)]
fn not_scalars(instance: &Instance3, function: &str, nvr: usize, n_values: usize) -> Status {
    instance
        .error(&format!("{function}: nValues = {n_values} but nValueReferences = {nvr} (all variables are scalars)"))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBoolean(
    instance: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    values: *mut bool,
    n_values: usize,
) -> Fmi3Status {
    with(instance, "fmi3GetBoolean", MASK_GET, |instance| {
        if let Err(status) = scalars(instance, "fmi3GetBoolean", nvr, n_values) {
            return status;
        }
        let out = match unsafe { slice_argument_mut(values, nvr, "values[]") } {
            Ok(out) => out,
            Err(name) => return instance.error(&format!("fmi3GetBoolean: {name} is NULL")),
        };
        instance
            .get_booleans("fmi3GetBoolean", unsafe { slice_argument(vr, nvr, "valueReferences[]") }, |i, x| out[i] = x)
    })
}

/// Getters and setters of types this FMU has no variables of: any value reference is an error.
macro_rules! no_variables_of_type {
    ($($name:ident: $value:ty, $mask:expr;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: Fmi3Instance, vr: *const u32, nvr: usize, _values: $value, _n_values: usize) -> Fmi3Status {
            with(instance, stringify!($name), $mask, |i| {
                i.no_variables_of_type(stringify!($name), unsafe { slice_argument(vr, nvr, "valueReferences[]") })
            })
        }
    )*};
}

no_variables_of_type! {
    fmi3GetFloat32: *mut f32, MASK_GET;
    fmi3GetInt8: *mut i8, MASK_GET;
    fmi3GetUInt8: *mut u8, MASK_GET;
    fmi3GetInt16: *mut i16, MASK_GET;
    fmi3GetUInt16: *mut u16, MASK_GET;
    fmi3GetInt32: *mut i32, MASK_GET;
    fmi3GetUInt32: *mut u32, MASK_GET;
    fmi3GetInt64: *mut i64, MASK_GET;
    fmi3GetUInt64: *mut u64, MASK_GET;
    fmi3GetString: *mut *const c_char, MASK_GET;
    fmi3SetFloat32: *const f32, MASK_SET;
    fmi3SetInt8: *const i8, MASK_SET;
    fmi3SetUInt8: *const u8, MASK_SET;
    fmi3SetInt16: *const i16, MASK_SET;
    fmi3SetUInt16: *const u16, MASK_SET;
    fmi3SetInt32: *const i32, MASK_SET;
    fmi3SetUInt32: *const u32, MASK_SET;
    fmi3SetInt64: *const i64, MASK_SET;
    fmi3SetUInt64: *const u64, MASK_SET;
    fmi3SetBoolean: *const bool, MASK_SET;
    fmi3SetString: *const *const c_char, MASK_SET;
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n_values: usize,
) -> Fmi3Status {
    binary(instance, "fmi3GetBinary", MASK_GET, vr, nvr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: Fmi3Instance,
    vr: *const u32,
    nvr: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n_values: usize,
) -> Fmi3Status {
    binary(instance, "fmi3SetBinary", MASK_SET, vr, nvr)
}

fn binary(instance: Fmi3Instance, function: &str, mask: u32, vr: *const u32, nvr: usize) -> Fmi3Status {
    with(instance, function, mask, |instance| match unsafe { slice_argument(vr, nvr, "valueReferences[]") } {
        Err(name) => instance.error(&format!("{function}: {name} is NULL")),
        Ok([]) => Status::Ok,
        Ok(refs) => instance.error(&format!("{function}: value reference {} is not Binary", refs[0])),
    })
}

/// The arguments of a derivative call after the instance.
type DerivativeArguments = (*const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize);

/// `extern "C"` functions with the signature of FMI 3's derivative calls, each handing the
/// arguments after the instance, as one tuple, to its body. C's calling convention for all, so
/// that a call from one to another with the same arguments is a jump.
macro_rules! with_derivative_signature {
    ($($(#[$attribute:meta])* $visibility:vis fn $name:ident($instance:ident, $arguments:ident) $body:block)*) => {$(
        $(#[$attribute])*
        #[allow(clippy::too_many_arguments)] // the standard's signature
        $visibility unsafe extern "C" fn $name(
            $instance: Fmi3Instance,
            unknowns: *const u32,
            n_unknowns: usize,
            knowns: *const u32,
            n_knowns: usize,
            seed: *const f64,
            n_seed: usize,
            sensitivity: *mut f64,
            n_sensitivity: usize,
        ) -> Fmi3Status {
            let $arguments: DerivativeArguments =
                (unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity);
            $body
        }
    )*};
}

/// Calls one of [`with_derivative_signature`]'s functions with the tuple spread out again.
macro_rules! spread {
    ($function:ident($instance:expr, $arguments:expr)) => {{
        let (unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity) = $arguments;
        $function($instance, unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity)
    }};
}

with_derivative_signature! {
    #[no_mangle]
    pub fn fmi3GetDirectionalDerivative(instance, arguments) {
        // With AVX where the CPU has it: a column is then scaled by 32-byte moves.
        #[cfg(target_arch = "x86_64")]
        if unsafe { runs_avx::<Logger3>(instance) } {
            // SAFETY: the CPU has AVX.
            return unsafe { spread!(directional_derivative_avx(instance, arguments)) };
        }
        unsafe { spread!(directional_derivative_baseline(instance, arguments)) }
    }

    /// Out of line as the AVX build, so that the call above saves no registers for it.
    #[inline(never)]
    fn directional_derivative_baseline(instance, arguments) {
        unsafe { directional_derivative(instance, arguments) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn directional_derivative_avx(instance, arguments) {
        unsafe { directional_derivative(instance, arguments) }
    }

    /// `fmi3GetDirectionalDerivative`, every argument checked. Out of line, so that the short
    /// path saves no registers for it.
    #[inline(never)]
    fn checked_directional_derivative(instance, arguments) {
        unsafe { checked_derivative("fmi3GetDirectionalDerivative", false, instance, arguments) }
    }

    #[no_mangle]
    pub fn fmi3GetAdjointDerivative(instance, arguments) {
        unsafe { checked_derivative("fmi3GetAdjointDerivative", true, instance, arguments) }
    }
}

/// A column of the outputs' Jacobian by the short path; any other call checked.
#[inline(always)]
unsafe fn directional_derivative(instance: Fmi3Instance, arguments: DerivativeArguments) -> Fmi3Status {
    let (unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity) = arguments;
    let lists = ((unknowns, n_unknowns), (knowns, n_knowns));
    if let Some(status) = unsafe {
        current_column::<Logger3>(instance, MASK_DERIVATIVES, lists, (seed, n_seed), (sensitivity, n_sensitivity))
    } {
        return status;
    }
    unsafe { spread!(checked_directional_derivative(instance, arguments)) }
}

/// A directional (or, with `adjoint`, adjoint) derivative, every argument checked.
#[inline(always)]
unsafe fn checked_derivative(
    function: &str,
    adjoint: bool,
    instance: Fmi3Instance,
    (unknowns, n_unknowns, knowns, n_knowns, seed, n_seed, sensitivity, n_sensitivity): DerivativeArguments,
) -> Fmi3Status {
    with(instance, function, MASK_DERIVATIVES, |instance| unsafe {
        instance.derivative(
            function,
            (slice_argument(unknowns, n_unknowns, "unknowns[]"), slice_argument(knowns, n_knowns, "knowns[]")),
            slice_argument(seed, n_seed, "seed[]"),
            slice_argument_mut(sensitivity, n_sensitivity, "sensitivity[]"),
            adjoint,
        )
    })
}

/// Functions of interface types and features this FMU does not have.
macro_rules! not_supported {
    ($($name:ident($($arg:ident: $ty:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: Fmi3Instance, $($arg: $ty),*) -> Fmi3Status {
            $(let _ = $arg;)*
            with(instance, stringify!($name), ANY, |instance| {
                instance.error(concat!(stringify!($name), ": not supported by this FMU (no clocks, and no event mode in co-simulation)"))
            })
        }
    )*};
}

not_supported! {
    fmi3GetClock(vr: *const u32, nvr: usize, values: *mut bool);
    fmi3SetClock(vr: *const u32, nvr: usize, values: *const bool);
    fmi3GetNumberOfVariableDependencies(vr: u32, n: *mut usize);
    fmi3GetVariableDependencies(dependent: u32, element_dependent: *mut usize, independents: *mut u32, element_independents: *mut usize, kinds: *mut c_int, n: usize);
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3GetIntervalDecimal(vr: *const u32, nvr: usize, intervals: *mut f64, qualifiers: *mut c_int);
    fmi3GetIntervalFraction(vr: *const u32, nvr: usize, counters: *mut u64, resolutions: *mut u64, qualifiers: *mut c_int);
    fmi3GetShiftDecimal(vr: *const u32, nvr: usize, shifts: *mut f64);
    fmi3GetShiftFraction(vr: *const u32, nvr: usize, counters: *mut u64, resolutions: *mut u64);
    fmi3SetIntervalDecimal(vr: *const u32, nvr: usize, intervals: *const f64);
    fmi3SetIntervalFraction(vr: *const u32, nvr: usize, counters: *const u64, resolutions: *const u64);
    fmi3SetShiftDecimal(vr: *const u32, nvr: usize, shifts: *const f64);
    fmi3SetShiftFraction(vr: *const u32, nvr: usize, counters: *const u64, resolutions: *const u64);
    fmi3EnterStepMode();
    fmi3GetOutputDerivatives(vr: *const u32, nvr: usize, orders: *const i32, values: *mut f64, n_values: usize);
    fmi3ActivateModelPartition(clock: u32, time: f64);
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: Fmi3Instance, fmu_state: *mut *mut c_void) -> Fmi3Status {
    with(instance, "fmi3GetFMUState", MASK_FMU_STATE, |i| unsafe { i.save_state("fmi3GetFMUState", fmu_state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: Fmi3Instance, fmu_state: *mut c_void) -> Fmi3Status {
    with(instance, "fmi3SetFMUState", MASK_FMU_STATE, |i| unsafe { i.restore_state("fmi3SetFMUState", fmu_state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: Fmi3Instance, fmu_state: *mut *mut c_void) -> Fmi3Status {
    with(instance, "fmi3FreeFMUState", MASK_FMU_STATE, |i| unsafe { i.free_state("fmi3FreeFMUState", fmu_state) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: Fmi3Instance,
    _fmu_state: *mut c_void,
    size: *mut usize,
) -> Fmi3Status {
    with(instance, "fmi3SerializedFMUStateSize", MASK_FMU_STATE, |i| {
        i.serialized_size("fmi3SerializedFMUStateSize", size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: Fmi3Instance,
    fmu_state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    with(instance, "fmi3SerializeFMUState", MASK_FMU_STATE, |i| {
        i.serialize_state("fmi3SerializeFMUState", fmu_state, bytes, size)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: Fmi3Instance,
    bytes: *const u8,
    size: usize,
    fmu_state: *mut *mut c_void,
) -> Fmi3Status {
    with(instance, "fmi3DeserializeFMUState", MASK_FMU_STATE, |i| unsafe {
        i.deserialize_state("fmi3DeserializeFMUState", bytes, size, fmu_state)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: Fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    with(instance, "fmi3DoStep", MASK_DO_STEP, |instance| {
        let outs = unsafe {
            (
                event_handling_needed.as_mut(),
                terminate_simulation.as_mut(),
                early_return.as_mut(),
                last_successful_time.as_mut(),
            )
        };
        let (Some(event), Some(terminate), Some(early), Some(last)) = outs else {
            return instance.error("fmi3DoStep: an output argument (eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime) is NULL");
        };
        let status = do_step(instance, "fmi3DoStep", current_communication_point, communication_step_size);
        *event = false;
        *terminate = false;
        *early = false;
        *last = instance.model.time();
        status
    })
}
