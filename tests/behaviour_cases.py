"""FMI behaviour cases, each run in its own process by test_behaviour.py (a crash of the FMU is
then a failed test, not a dead test runner): `python behaviour_cases.py CASE`."""

import ctypes
import math
import struct
import sys
import threading
from ctypes import byref, c_double, c_int, c_size_t, c_void_p

from conftest import FMI2, FMI3
from fmi_ctypes import ERROR, OK, WARNING, CallbackFunctions, EventInfo, Fmi2, Fmi3

FORCES = [f"F{i}" for i in range(1, 7)]
CASES = {}


def case(function):
    CASES[function.__name__] = function
    return function


# ---- instantiation ----

@case
def fmi2_wrong_guid_gives_null():
    fmu = Fmi2(FMI2)
    assert not fmu.instantiate(guid=b"{00000000-0000-0000-0000-000000000000}")
    assert "does not match" in fmu.log_text() and fmu.token in fmu.log_text()
    assert not fmu.instantiate(guid=None or b"")


@case
def fmi2_null_callbacks_or_logger_give_null():
    fmu = Fmi2(FMI2)
    assert not fmu.instantiate(callbacks=None)
    no_logger = CallbackFunctions()
    assert not fmu.instantiate(callbacks=byref(no_logger))


@case
def fmi2_empty_or_null_instance_name_gives_null():
    fmu = Fmi2(FMI2)
    assert not fmu.instantiate(name=b"")
    assert not fmu.instantiate(name=b"   ")
    assert not fmu.instantiate(name=None)
    assert "instance name" in fmu.log_text()


@case
def fmi3_wrong_token_empty_name_give_null():
    fmu = Fmi3(FMI3)
    assert not fmu.instantiate(token=b"{00000000-0000-0000-0000-000000000000}")
    assert "does not match" in fmu.log_text()
    assert not fmu.instantiate(name=b"")
    assert not fmu.instantiate(name=None)
    # No logger is legal in FMI 3: nothing is logged, nothing crashes.
    assert not fmu.instantiate(token=b"wrong", logger=False)
    c = fmu.instantiate(logger=False)
    assert c
    fmu.library.fmi3FreeInstance(c)


@case
def resource_locations_null_percent_encoded_and_non_ascii_work():
    fmu2, fmu3 = Fmi2(FMI2), Fmi3(FMI3)
    for resources in [None, b"file:///tmp/a%20rig%25/resources", "file:///tmp/Windkanal_ü_€/resources".encode()]:
        c = fmu2.library.fmi2Instantiate(b"psu6", 1, fmu2.token.encode(), resources, byref(fmu2.callbacks), 0, 0)
        assert c, resources
        fmu2.library.fmi2FreeInstance(c)
        c = fmu3.library.fmi3InstantiateCoSimulation(b"psu6", fmu3.token.encode(), resources, False, False, False, False, None, 0,
                                                    None, fmu3._logger, None)
        assert c, resources
        fmu3.library.fmi3FreeInstance(c)


# ---- arguments and call sequence ----

@case
def null_pointers_are_errors_with_a_message():
    fmu = Fmi2(FMI2)
    c = fmu.initialized()
    out = (c_double * 1)()
    assert fmu.library.fmi2GetReal(c, None, 1, out) == ERROR
    assert fmu.library.fmi2GetReal(c, fmu.refs("F1"), 1, None) == ERROR
    assert fmu.library.fmi2SetReal(c, None, 1, out) == ERROR
    assert fmu.library.fmi2GetReal(c, None, 0, None) == OK
    assert fmu.library.fmi2GetReal(None, fmu.refs("F1"), 1, out) == ERROR
    assert "vr[] is NULL" in fmu.log_text() and "value[] is NULL" in fmu.log_text()
    fmu3 = Fmi3(FMI3)
    c3 = fmu3.initialized()
    assert fmu3.library.fmi3GetFloat64(c3, None, 1, out, 1) == ERROR
    assert fmu3.library.fmi3DoStep(c3, 0.0, 1e-3, True, None, None, None, None) == ERROR
    assert "valueReferences[] is NULL" in fmu3.log_text() and "is NULL" in fmu3.log_text()


@case
def unknown_value_references_are_errors():
    fmu = Fmi2(FMI2)
    c = fmu.initialized()
    out = (c_double * 1)()
    assert fmu.library.fmi2GetReal(c, (ctypes.c_uint * 1)(999), 1, out) == ERROR
    assert fmu.library.fmi2SetReal(c, (ctypes.c_uint * 1)(999), 1, out) == ERROR
    assert "unknown value reference 999" in fmu.log_text()
    fmu3 = Fmi3(FMI3)
    c3 = fmu3.initialized()
    assert fmu3.library.fmi3GetFloat64(c3, (ctypes.c_uint * 1)(4242), 1, out, 1) == ERROR
    assert "unknown value reference 4242" in fmu3.log_text()


@case
def calls_in_the_wrong_state_are_errors():
    fmu = Fmi2(FMI2)
    c = fmu.instantiate()
    assert fmu.library.fmi2DoStep(c, 0.0, 1e-3, 1) == ERROR
    assert fmu.library.fmi2ExitInitializationMode(c) == ERROR
    assert "fmi2DoStep: not allowed in Instantiated" in fmu.log_text()
    c = fmu.initialized()
    # Parameters are fixed once initialized.
    assert fmu.set(c, platform_mass=25.0) == ERROR
    assert "platform_mass" in fmu.log_text()
    # Model-exchange functions on a co-simulation instance.
    assert fmu.library.fmi2SetTime(c, 0.1) == ERROR
    assert "only for model exchange" in fmu.log_text()
    fmu3 = Fmi3(FMI3)
    c3 = fmu3.instantiate()
    assert fmu3.do_step(c3, 0.0, 1e-3)[0] == ERROR
    assert fmu3.library.fmi3EnterEventMode(c3) == ERROR
    assert "not allowed in Instantiated" in fmu3.log_text()


@case
def non_positive_or_out_of_sync_steps_are_errors():
    fmu = Fmi2(FMI2)
    c = fmu.initialized()
    assert fmu.library.fmi2DoStep(c, 0.0, 0.0, 1) == ERROR
    assert fmu.library.fmi2DoStep(c, 0.0, -1e-3, 1) == ERROR
    assert fmu.library.fmi2DoStep(c, 0.0, math.nan, 1) == ERROR
    assert fmu.library.fmi2DoStep(c, 0.0, math.inf, 1) == ERROR
    assert fmu.library.fmi2DoStep(c, 0.5, 1e-3, 1) == ERROR
    assert fmu.library.fmi2DoStep(c, 0.0, 1e-3, 1) == OK
    assert fmu.library.fmi2DoStep(c, 1e-3, 1e-3, 1) == OK
    text = fmu.log_text()
    assert "step size must be positive" in text and "out of sync" in text
    fmu3 = Fmi3(FMI3)
    c3 = fmu3.initialized()
    assert fmu3.do_step(c3, 0.0, 0.0)[0] == ERROR
    assert fmu3.do_step(c3, 0.2, 1e-3)[0] == ERROR
    assert fmu3.do_step(c3, 0.0, 1e-3) == (OK, 1e-3)


@case
def percent_signs_in_logged_text_are_escaped_for_the_printf_logger():
    fmu = Fmi2(FMI2)
    c = fmu.instantiate(name=b"rig_100%_load_%s%n")
    assert c
    assert fmu.library.fmi2DoStep(c, 0.0, 1e-3, 1) == ERROR
    message = fmu.log_text()
    assert "rig_100%%_load_%%s%%n" not in message  # the name goes in its own argument
    # The message itself names the function; make it carry a % through an unknown category.
    categories = (ctypes.c_char_p * 1)(b"100%_bogus")
    fmu.library.fmi2SetDebugLogging.argtypes = [c_void_p, c_int, c_size_t, c_void_p]
    assert fmu.library.fmi2SetDebugLogging(c, 1, 1, categories) == ERROR
    assert '"100%%_bogus"' in fmu.log_text(), fmu.log_text()


# ---- invalid inputs ----

def check_invalid_input(fmu, c, step, bad, named):
    assert fmu.set(c, pitch=0.1, pitch_dot=0.3) == OK
    assert step() == OK
    status, before = fmu.get(c, *FORCES)
    assert status == OK and fmu.reachable(c)
    assert fmu.set(c, **bad) == OK
    assert step() == WARNING
    status, after = fmu.get(c, *FORCES)
    assert status == WARNING
    assert after == before, "the forces keep their last valid values"
    assert all(math.isfinite(v) for v in after)
    assert not fmu.reachable(c)
    assert named in fmu.log_text(), fmu.log_text()
    # Valid inputs again: valid results again.
    assert fmu.set(c, **{k: 0.0 for k in bad}) == OK
    assert step() == OK and fmu.reachable(c)


def stepper(fmu, c):
    """A function doing the next 1 ms communication step of instance c."""
    t = [0.0]

    def step():
        if isinstance(fmu, Fmi2):
            status = fmu.library.fmi2DoStep(c, t[0], 1e-3, 1)
            t[0] += 1e-3
        else:
            status, t[0] = fmu.do_step(c, t[0], 1e-3)
        return status

    return step


@case
def nan_inputs_warn_and_name_the_input():
    fmu = Fmi2(FMI2)
    c = fmu.initialized()
    step = stepper(fmu, c)
    check_invalid_input(fmu, c, step, {"yaw_ddot": math.nan}, "yaw_ddot")
    check_invalid_input(fmu, c, step, {"load_My": math.inf}, "load_My")
    fmu3 = Fmi3(FMI3)
    c3 = fmu3.initialized()
    check_invalid_input(fmu3, c3, stepper(fmu3, c3), {"roll": math.nan}, "roll")


@case
def unreachable_poses_warn_and_name_the_chain():
    fmu = Fmi2(FMI2)
    c = fmu.initialized()
    check_invalid_input(fmu, c, stepper(fmu, c), {"z": 1.5}, "chain 1: unreachable")


@case
def leaving_the_stroke_clears_within_stroke_and_is_logged_once_per_excursion():
    for fmu in (Fmi2(FMI2), Fmi3(FMI3)):
        c = fmu.initialized()
        step = stepper(fmu, c)
        assert step() == OK and fmu.boolean(c, "within_stroke") == (OK, True)
        excursions = lambda: fmu.log_text().count("within_stroke is false")
        assert fmu.set(c, pitch=0.52) == OK
        assert step() == WARNING, "the step that leaves the stroke warns"
        assert fmu.boolean(c, "within_stroke") == (OK, False)
        assert fmu.reachable(c), "the pose is valid, only beyond the travel limits"
        assert excursions() == 1 and "slider" in fmu.log_text() and "slider 2 is 0.036254 m outside its stroke [-1.3, -0.6] m" in fmu.log_text(), fmu.log_text()
        assert step() == OK and step() == OK, "the same excursion is not reported again"
        assert excursions() == 1
        assert fmu.set(c, pitch=0.0) == OK and step() == OK
        assert fmu.boolean(c, "within_stroke") == (OK, True)
        assert fmu.set(c, pitch=0.52) == OK and step() == WARNING
        assert excursions() == 2, "a new excursion is reported"


@case
def a_derivative_call_that_evaluates_reports_the_stroke_notice():
    # Inputs set, then a Jacobian asked for before any read: the call that evaluates warns.
    for fmu in (Fmi2(FMI2), Fmi3(FMI3)):
        c = fmu.initialized()
        step = stepper(fmu, c)
        assert step() == OK
        unknowns, knowns = fmu.refs("F2", "jacobian_condition"), fmu.refs("pitch")
        seed, sensitivity = (c_double * 1)(1.0), (c_double * 2)()
        lib = fmu.library
        if isinstance(fmu, Fmi2):
            lib.fmi2GetDirectionalDerivative.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_void_p]
            derivative = lambda: lib.fmi2GetDirectionalDerivative(c, unknowns, 2, knowns, 1, seed, sensitivity)
        else:
            lib.fmi3GetDirectionalDerivative.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_size_t, c_void_p, c_size_t]
            derivative = lambda: lib.fmi3GetDirectionalDerivative(c, unknowns, 2, knowns, 1, seed, 1, sensitivity, 2)
        assert fmu.set(c, pitch=0.52) == OK
        assert derivative() == WARNING, fmu.log_text()
        assert "slider 2 is 0.036254 m outside its stroke [-1.3, -0.6] m" in fmu.log_text(), fmu.log_text()
        assert math.isfinite(sensitivity[0]) and sensitivity[0] != 0.0
        excursions = fmu.log_text().count("within_stroke is false")
        assert derivative() == OK and step() == OK, "the same excursion is not reported again"
        assert fmu.log_text().count("within_stroke is false") == excursions == 1, fmu.log_text()


@case
def poses_beyond_max_jacobian_condition_warn_like_singular_ones():
    fmu = Fmi2(FMI2)
    _, (condition,) = fmu.get(fmu.initialized(pitch=0.1, z=0.05), "jacobian_condition")
    assert 1.0 < condition < 1e6

    def exit_with(largest):
        c = fmu.instantiate()
        assert fmu.library.fmi2EnterInitializationMode(c) == OK
        assert fmu.set(c, pitch=0.1, z=0.05, max_jacobian_condition=largest) == OK
        return c, fmu.library.fmi2ExitInitializationMode(c)

    c, status = exit_with(condition * (1 + 1e-9))
    assert status == OK and fmu.reachable(c)
    c, status = exit_with(condition * (1 - 1e-9))
    assert status == WARNING and not fmu.reachable(c)
    assert "exceeds max_jacobian_condition" in fmu.log_text(), fmu.log_text()
    _, status = exit_with(0.5)
    assert status == ERROR and "max_jacobian_condition: must be finite and at least 1" in fmu.log_text()


@case
def finite_inputs_that_overflow_the_outputs_warn():
    for fmu in (Fmi2(FMI2), Fmi3(FMI3)):
        c = fmu.initialized()
        # A load: rates and accelerations this large extrapolate the pose out of reach first.
        check_invalid_input(fmu, c, stepper(fmu, c), {"load_Mz": 1.7e308}, "overflowed")


@case
def non_physical_parameters_fail_initialization_with_the_name():
    fmu = Fmi2(FMI2)
    c = fmu.instantiate()
    assert fmu.library.fmi2EnterInitializationMode(c) == OK
    assert fmu.set(c, platform_mass=-3.0) == OK
    assert fmu.library.fmi2ExitInitializationMode(c) == ERROR
    assert "platform_mass" in fmu.log_text() and "positive" in fmu.log_text()


@case
def steps_that_end_beyond_finite_time_or_do_not_advance_are_errors():
    fmu = Fmi2(FMI2)
    c = fmu.instantiate()
    assert fmu.library.fmi2SetupExperiment(c, 0, 0.0, 1e308, 0, 0.0) == OK
    assert fmu.library.fmi2EnterInitializationMode(c) == OK and fmu.library.fmi2ExitInitializationMode(c) == OK
    assert fmu.library.fmi2DoStep(c, 1e308, 1e308, 1) == ERROR
    assert "not a finite time" in fmu.log_text(), fmu.log_text()
    assert fmu.get(c, "time") == (OK, [1e308]), "time is unchanged"
    assert fmu.library.fmi2DoStep(c, 1e308, 1e-3, 1) == ERROR
    assert "time would not advance" in fmu.log_text(), fmu.log_text()
    fmu3 = Fmi3(FMI3)
    c3 = fmu3.instantiate()
    assert fmu3.library.fmi3EnterInitializationMode(c3, False, 0.0, 1e308, False, 0.0) == OK
    assert fmu3.library.fmi3ExitInitializationMode(c3) == OK
    status, last = fmu3.do_step(c3, 1e308, 1e308)
    assert status == ERROR and math.isfinite(last), last
    assert fmu3.do_step(c3, 1e308, 1.0)[0] == ERROR


def serialized(fmu, c):
    """The bytes of the current FMU state of FMI 2 instance c."""
    lib = fmu.library
    state = c_void_p()
    assert lib.fmi2GetFMUstate(c, byref(state)) == OK
    size = c_size_t()
    assert lib.fmi2SerializedFMUstateSize(c, state, byref(size)) == OK
    data = (ctypes.c_char * size.value)()
    assert lib.fmi2SerializeFMUstate(c, state, data, size) == OK
    assert lib.fmi2FreeFMUstate(c, byref(state)) == OK
    return bytearray(data.raw)


@case
def forged_or_foreign_fmu_states_are_refused():
    fmu = Fmi2(FMI2)
    lib = fmu.library
    c = fmu.initialized(pitch=0.05)
    assert lib.fmi2DoStep(c, 0.0, 1e-3, 1) == OK
    good = serialized(fmu, c)
    header = 4 + 16 + 16  # instance state, format, rig fingerprint; then 8 bytes per signal

    def refused(data, why):
        copy = c_void_p()
        buffer = (ctypes.c_char * len(data)).from_buffer_copy(bytes(data))
        assert lib.fmi2DeSerializeFMUstate(c, buffer, len(data), byref(copy)) == ERROR
        assert why in fmu.log_text(), (why, fmu.log_text())
        assert not copy.value

    nan = bytearray(good)
    nan[300:500] = struct.pack("<d", math.nan) * 25
    refused(nan, "not a state of this FMU")
    flags = bytearray(good)
    flags[-8] = 7
    refused(flags, "a flag byte is 7")
    other_rig = bytearray(good)
    other_rig[25] ^= 0xFF
    refused(other_rig, "another rig")
    mass = fmu.refs("platform_mass")[0]
    negative = bytearray(good)
    negative[header + 8 * mass:header + 8 * mass + 8] = struct.pack("<d", -1.0)
    refused(negative, "platform_mass")
    # A NaN input is what SetReal accepts: the restored state evaluates it and warns.
    pitch = fmu.refs("pitch")[0]
    bad_input = bytearray(good)
    bad_input[header + 8 * pitch:header + 8 * pitch + 8] = struct.pack("<d", math.nan)
    copy = c_void_p()
    buffer = (ctypes.c_char * len(bad_input)).from_buffer_copy(bytes(bad_input))
    assert lib.fmi2DeSerializeFMUstate(c, buffer, len(bad_input), byref(copy)) == OK
    assert lib.fmi2SetFMUstate(c, copy) == OK
    status, forces = fmu.get(c, *FORCES)
    assert status == WARNING and all(math.isfinite(f) for f in forces) and not fmu.reachable(c)
    # A state of another instance is not accepted, nor freed, by this one.
    other = fmu.initialized()
    foreign = c_void_p()
    assert lib.fmi2GetFMUstate(other, byref(foreign)) == OK
    assert lib.fmi2SetFMUstate(c, foreign) == ERROR
    assert lib.fmi2FreeFMUstate(c, byref(foreign)) == ERROR and foreign.value
    assert "not a state of this instance" in fmu.log_text()
    assert lib.fmi2FreeFMUstate(other, byref(foreign)) == OK
    assert lib.fmi2FreeFMUstate(c, byref(copy)) == OK


# ---- state, reset, model exchange ----

@case
def fmu_state_get_set_and_serialize_restore_the_outputs():
    fmu = Fmi2(FMI2)
    c = fmu.initialized(pitch=0.05)
    lib = fmu.library
    assert lib.fmi2DoStep(c, 0.0, 1e-3, 1) == OK
    _, saved_forces = fmu.get(c, *FORCES)
    state = c_void_p()
    assert lib.fmi2GetFMUstate(c, byref(state)) == OK
    size = c_size_t()
    assert lib.fmi2SerializedFMUstateSize(c, state, byref(size)) == OK
    data = (ctypes.c_char * size.value)()
    assert lib.fmi2SerializeFMUstate(c, state, data, size) == OK
    assert lib.fmi2SerializeFMUstate(c, state, data, size.value - 1) == ERROR
    # Move on, then restore.
    assert fmu.set(c, pitch=-0.1, x=0.05) == OK
    assert lib.fmi2DoStep(c, 1e-3, 1e-3, 1) == OK
    assert fmu.get(c, *FORCES)[1] != saved_forces
    assert lib.fmi2SetFMUstate(c, state) == OK
    assert fmu.get(c, *FORCES) == (OK, saved_forces)
    assert fmu.get(c, "time", "pitch") == (OK, [1e-3, 0.05])
    # A deserialized copy restores the same.
    assert lib.fmi2DoStep(c, 1e-3, 1e-3, 1) == OK
    copy = c_void_p()
    assert lib.fmi2DeSerializeFMUstate(c, data, size, byref(copy)) == OK
    assert lib.fmi2DeSerializeFMUstate(c, data, size.value - 3, byref(copy)) == ERROR
    assert lib.fmi2SetFMUstate(c, copy) == OK
    assert fmu.get(c, *FORCES) == (OK, saved_forces)
    assert lib.fmi2FreeFMUstate(c, byref(state)) == OK and not state.value
    assert lib.fmi2FreeFMUstate(c, byref(copy)) == OK
    fmu3 = Fmi3(FMI3)
    c3 = fmu3.initialized(pitch=0.05)
    lib3 = fmu3.library
    state3 = c_void_p()
    assert lib3.fmi3GetFMUState(c3, byref(state3)) == OK
    _, before = fmu3.get(c3, *FORCES)
    assert fmu3.set(c3, pitch=0.1) == OK
    assert fmu3.get(c3, *FORCES)[1] != before
    assert lib3.fmi3SerializedFMUStateSize(c3, state3, byref(size)) == OK
    data3 = (ctypes.c_char * size.value)()
    assert lib3.fmi3SerializeFMUState(c3, state3, data3, size) == OK
    copy3 = c_void_p()
    assert lib3.fmi3DeserializeFMUState(c3, data3, size, byref(copy3)) == OK
    assert lib3.fmi3SetFMUState(c3, copy3) == OK
    assert fmu3.get(c3, *FORCES) == (OK, before)
    assert lib3.fmi3FreeFMUState(c3, byref(state3)) == OK and lib3.fmi3FreeFMUState(c3, byref(copy3)) == OK


@case
def reset_returns_to_the_start_values():
    for fmu in (Fmi2(FMI2), Fmi3(FMI3)):
        version = "fmi2" if isinstance(fmu, Fmi2) else "fmi3"
        lib = fmu.library
        c = fmu.initialized(pitch=0.1)
        _, first = fmu.get(c, *FORCES)
        assert getattr(lib, f"{version}Reset")(c) == OK
        if version == "fmi2":
            assert lib.fmi2EnterInitializationMode(c) == OK
        else:
            assert lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
        assert fmu.get(c, "pitch", "platform_mass") == (OK, [0.0, 20.0])
        assert fmu.set(c, pitch=0.1) == OK
        assert getattr(lib, f"{version}ExitInitializationMode")(c) == OK
        assert fmu.get(c, *FORCES) == (OK, first)
        getattr(lib, f"{version}FreeInstance")(c)


@case
def model_exchange_has_no_states_and_no_events():
    fmu = Fmi2(FMI2)
    lib = fmu.library
    c = fmu.initialized(kind=0, pitch=0.1)
    info = EventInfo(newDiscreteStatesNeeded=1)
    assert lib.fmi2NewDiscreteStates(c, byref(info)) == OK and info.newDiscreteStatesNeeded == 0
    assert lib.fmi2EnterContinuousTimeMode(c) == OK
    assert lib.fmi2SetTime(c, 0.25) == OK
    assert lib.fmi2GetDerivatives(c, None, 0) == OK
    assert lib.fmi2GetDerivatives(c, None, 2) == ERROR
    enter, terminate = c_int(7), c_int(7)
    assert lib.fmi2CompletedIntegratorStep(c, 1, byref(enter), byref(terminate)) == OK
    assert (enter.value, terminate.value) == (0, 0)
    assert lib.fmi2DoStep(c, 0.0, 1e-3, 1) == ERROR
    assert fmu.get(c, "time")[1] == [0.25]


# ---- many instances ----

def ramp_forces(fmu, steps=200):
    """Forces along a uniformly accelerated pitch and heave, from rest."""
    c = fmu.initialized()
    rows = []
    for k in range(steps):
        t = k * 1e-3
        fmu.set(c, pitch=t * t, pitch_dot=2 * t, pitch_ddot=2.0, z=0.01 * t, z_dot=0.01)
        if isinstance(fmu, Fmi2):
            assert fmu.library.fmi2DoStep(c, t, 1e-3, 1) == OK
        else:
            assert fmu.do_step(c, t, 1e-3)[0] == OK
        rows.append(fmu.get(c, *FORCES)[1])
    return rows


@case
def eight_threads_with_their_own_instances_match_a_single_instance():
    for cls, path in ((Fmi2, FMI2), (Fmi3, FMI3)):
        fmu = cls(path)
        single = ramp_forces(fmu)
        results = [None] * 8

        def worker(k):
            results[k] = ramp_forces(fmu)

        threads = [threading.Thread(target=worker, args=(k,)) for k in range(8)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert all(r == single for r in results)


def resident_kib():
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS"))


@case
def a_thousand_instantiate_free_cycles_do_not_grow_memory():
    fmu, fmu3 = Fmi2(FMI2), Fmi3(FMI3)

    def cycles(n):
        for _ in range(n):
            c = fmu.initialized()
            fmu.library.fmi2DoStep(c, 0.0, 1e-3, 1)
            fmu.library.fmi2FreeInstance(c)
            c3 = fmu3.initialized()
            fmu3.library.fmi3FreeInstance(c3)

    cycles(100)  # warm up allocator pools
    before = resident_kib()
    cycles(1000)
    growth = resident_kib() - before
    assert growth < 512, f"resident memory grew by {growth} KiB over 1000 cycles"


if __name__ == "__main__":
    name = sys.argv[1]
    CASES[name]()
    print(f"ok {name}")
