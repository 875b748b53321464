"""Direct ctypes access to the FMU's C functions, for the behaviour tests (what fmpy's
high-level API does not let a test do: NULL pointers, wrong states, raw log messages)."""

import ctypes
from ctypes import CFUNCTYPE, POINTER, byref, c_bool, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path

from fmpy import extract, read_model_description

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3

FMI2_LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
FMI3_LOGGER = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)


class CallbackFunctions(ctypes.Structure):
    _fields_ = [
        ("logger", FMI2_LOGGER),
        ("allocateMemory", c_void_p),
        ("freeMemory", c_void_p),
        ("stepFinished", c_void_p),
        ("componentEnvironment", c_void_p),
    ]


class EventInfo(ctypes.Structure):
    _fields_ = [
        ("newDiscreteStatesNeeded", c_int),
        ("terminateSimulation", c_int),
        ("nominalsOfContinuousStatesChanged", c_int),
        ("valuesOfContinuousStatesChanged", c_int),
        ("nextEventTimeDefined", c_int),
        ("nextEventTime", c_double),
    ]


class Fmu:
    """An extracted FMU: its library, model description and value references by name."""

    def __init__(self, path):
        self.directory = Path(extract(str(path)))
        self.description = read_model_description(str(path))
        self.token = self.description.guid
        binaries = next((self.directory / "binaries").iterdir())
        self.library = ctypes.CDLL(str(next(binaries.glob("*.so"))))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages = []
        self.resource_uri = (self.directory / "resources").as_uri()

    def refs(self, *names):
        return (c_uint * len(names))(*[self.vr[n] for n in names])

    def log_text(self):
        return "\n".join(m for _, m in self.messages)


class Fmi2(Fmu):
    def __init__(self, path):
        super().__init__(path)
        lib = self.library
        lib.fmi2Instantiate.restype = c_void_p
        lib.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, POINTER(CallbackFunctions), c_int, c_int]
        for name in ["fmi2FreeInstance", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
                     "fmi2EnterEventMode", "fmi2EnterContinuousTimeMode", "fmi2CancelStep"]:
            getattr(lib, name).argtypes = [c_void_p]
        lib.fmi2FreeInstance.restype = None
        lib.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
        for name in ["fmi2GetReal", "fmi2SetReal"]:
            getattr(lib, name).argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
        lib.fmi2GetBoolean.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
        lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
        lib.fmi2GetFMUstate.argtypes = [c_void_p, POINTER(c_void_p)]
        lib.fmi2SetFMUstate.argtypes = [c_void_p, c_void_p]
        lib.fmi2FreeFMUstate.argtypes = [c_void_p, POINTER(c_void_p)]
        lib.fmi2SerializedFMUstateSize.argtypes = [c_void_p, c_void_p, POINTER(c_size_t)]
        lib.fmi2SerializeFMUstate.argtypes = [c_void_p, c_void_p, c_void_p, c_size_t]
        lib.fmi2DeSerializeFMUstate.argtypes = [c_void_p, c_void_p, c_size_t, POINTER(c_void_p)]
        lib.fmi2NewDiscreteStates.argtypes = [c_void_p, POINTER(EventInfo)]
        lib.fmi2SetTime.argtypes = [c_void_p, c_double]
        lib.fmi2GetDerivatives.argtypes = [c_void_p, c_void_p, c_size_t]
        lib.fmi2CompletedIntegratorStep.argtypes = [c_void_p, c_int, POINTER(c_int), POINTER(c_int)]

        def logger(env, name, status, category, message):
            self.messages.append((status, message.decode("utf-8", "replace")))

        self._logger = FMI2_LOGGER(logger)
        self.callbacks = CallbackFunctions(logger=self._logger)

    def instantiate(self, name=b"psu6", kind=1, guid=None, resources=None, callbacks=True):
        guid = self.token.encode() if guid is None else guid
        resources = self.resource_uri.encode() if resources is None else resources
        functions = byref(self.callbacks) if callbacks is True else callbacks
        return self.library.fmi2Instantiate(name, kind, guid, resources, functions, 0, 0)

    def initialized(self, kind=1, **inputs):
        c = self.instantiate(kind=kind)
        assert c
        assert self.library.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK
        assert self.library.fmi2EnterInitializationMode(c) == OK
        self.set(c, **inputs)
        assert self.library.fmi2ExitInitializationMode(c) == OK
        return c

    def set(self, c, **values):
        if values:
            refs = self.refs(*values)
            data = (c_double * len(values))(*values.values())
            return self.library.fmi2SetReal(c, refs, len(values), data)
        return OK

    def get(self, c, *names):
        refs = self.refs(*names)
        out = (c_double * len(names))()
        status = self.library.fmi2GetReal(c, refs, len(names), out)
        return status, list(out)

    def boolean(self, c, name):
        out = (c_int * 1)()
        status = self.library.fmi2GetBoolean(c, self.refs(name), 1, out)
        return status, bool(out[0])

    def reachable(self, c):
        status, value = self.boolean(c, "reachable")
        assert status == OK
        return value


class Fmi3(Fmu):
    def __init__(self, path):
        super().__init__(path)
        lib = self.library
        lib.fmi3InstantiateCoSimulation.restype = c_void_p
        lib.fmi3InstantiateCoSimulation.argtypes = [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool, c_void_p, c_size_t,
                                                    c_void_p, FMI3_LOGGER, c_void_p]
        for name in ["fmi3FreeInstance", "fmi3ExitInitializationMode", "fmi3Terminate", "fmi3Reset", "fmi3EnterEventMode"]:
            getattr(lib, name).argtypes = [c_void_p]
        lib.fmi3FreeInstance.restype = None
        lib.fmi3EnterInitializationMode.argtypes = [c_void_p, c_bool, c_double, c_double, c_bool, c_double]
        for name in ["fmi3GetFloat64", "fmi3SetFloat64", "fmi3GetBoolean"]:
            getattr(lib, name).argtypes = [c_void_p, c_void_p, c_size_t, c_void_p, c_size_t]
        lib.fmi3DoStep.argtypes = [c_void_p, c_double, c_double, c_bool, POINTER(c_bool), POINTER(c_bool), POINTER(c_bool), POINTER(c_double)]
        lib.fmi3GetFMUState.argtypes = [c_void_p, POINTER(c_void_p)]
        lib.fmi3SetFMUState.argtypes = [c_void_p, c_void_p]
        lib.fmi3FreeFMUState.argtypes = [c_void_p, POINTER(c_void_p)]
        lib.fmi3SerializedFMUStateSize.argtypes = [c_void_p, c_void_p, POINTER(c_size_t)]
        lib.fmi3SerializeFMUState.argtypes = [c_void_p, c_void_p, c_void_p, c_size_t]
        lib.fmi3DeserializeFMUState.argtypes = [c_void_p, c_void_p, c_size_t, POINTER(c_void_p)]

        def logger(env, status, category, message):
            self.messages.append((status, message.decode("utf-8", "replace")))

        self._logger = FMI3_LOGGER(logger)

    def instantiate(self, name=b"psu6", token=None, resources=None, logger=True):
        token = self.token.encode() if token is None else token
        resources = self.resource_uri.encode() if resources is None else resources
        log = self._logger if logger else FMI3_LOGGER()
        return self.library.fmi3InstantiateCoSimulation(name, token, resources, False, False, False, False, None, 0, None, log, None)

    def initialized(self, **inputs):
        c = self.instantiate()
        assert c
        assert self.library.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK
        self.set(c, **inputs)
        assert self.library.fmi3ExitInitializationMode(c) == OK
        return c

    def set(self, c, **values):
        if values:
            refs = self.refs(*values)
            data = (c_double * len(values))(*values.values())
            return self.library.fmi3SetFloat64(c, refs, len(values), data, len(values))
        return OK

    def get(self, c, *names):
        refs = self.refs(*names)
        out = (c_double * len(names))()
        status = self.library.fmi3GetFloat64(c, refs, len(names), out, len(names))
        return status, list(out)

    def boolean(self, c, name):
        out = (c_bool * 1)()
        status = self.library.fmi3GetBoolean(c, self.refs(name), 1, out, 1)
        return status, bool(out[0])

    def reachable(self, c):
        status, value = self.boolean(c, "reachable")
        assert status == OK
        return value

    def do_step(self, c, t, h):
        flags = [c_bool(), c_bool(), c_bool()]
        last = c_double()
        status = self.library.fmi3DoStep(c, t, h, True, byref(flags[0]), byref(flags[1]), byref(flags[2]), byref(last))
        return status, last.value
