"""Seeded random FMI call sequences, each in a forked child of a process that has loaded the
FMU, against what no call may do: crash or hang the host, return a non-finite output or time with
OK or Warning (inputs and parameters read back as set), or return OK where the standard requires
Error (a step that is not positive and
finite, or that ends at a non-finite time; a non-finite time set).

    python tests/fuzz_fmi.py fmi2-cs|fmi2-me|fmi3-cs SEQUENCES [FIRST_SEED]

prints one line of counts and exits non-zero on the first violation, naming its seed."""

import math
import os
import random
import sys
import time
from ctypes import byref, c_bool, c_char, c_double, c_int, c_size_t, c_uint, c_void_p

from fmi_ctypes import ERROR, OK, WARNING, Fmi2, Fmi3

VALUES = [0.0, 0.1, -0.2, 0.52, 1.5, 1e3, 1e200, -1e308, 1e308, math.nan, math.inf, -math.inf, 5e-324, 1.0]
STEPS = [1e-3, 1e-3, 0.5, 0.0, -1e-3, math.nan, math.inf, 1e-300, 1e308]
TIMES = [0.0, 1.0, -1.0, 1e308, math.nan, math.inf]
LENGTH = 40


class Violation(Exception):
    pass


def expect(condition, what):
    if not condition:
        raise Violation(what)


class Sequence:
    """One random call sequence on one instance; `call()` makes the next call."""

    def __init__(self, fmu, rng, mode):
        self.fmu, self.rng, self.mode = fmu, rng, mode
        self.lib = fmu.library
        variables = fmu.description.modelVariables
        self.reals = [v.valueReference for v in variables if v.type in ("Real", "Float64")]
        # What the FMU computes or keeps: inputs and parameters read back as they were set.
        self.computed = {v.valueReference for v in variables if v.causality in ("output", "independent")}
        self.booleans = [v.valueReference for v in variables if v.type == "Boolean"]
        self.refs = list(range(len(variables) + 3))  # some unknown ones too
        self.states = []
        self.time = 0.0

    def pick_refs(self, pool):
        return [self.rng.choice(pool) for _ in range(self.rng.randrange(1, 6))]

    def get_reals(self, refs):
        out = (c_double * len(refs))()
        array = (c_uint * len(refs))(*refs)
        if self.mode == "fmi3-cs":
            status = self.lib.fmi3GetFloat64(self.c, array, len(refs), out, len(refs))
        else:
            status = self.lib.fmi2GetReal(self.c, array, len(refs), out)
        if status in (OK, WARNING):
            bad = [(r, v) for r, v in zip(refs, out) if r in self.computed and not math.isfinite(v)]
            expect(not bad, f"GetReal {refs} -> {list(out)} with status {status}")
        return status, list(out)

    def set_reals(self, refs, values):
        array, data = (c_uint * len(refs))(*refs), (c_double * len(refs))(*values)
        if self.mode == "fmi3-cs":
            return self.lib.fmi3SetFloat64(self.c, array, len(refs), data, len(refs))
        return self.lib.fmi2SetReal(self.c, array, len(refs), data)

    def step(self, h):
        current = self.time if self.rng.random() < 0.9 else self.rng.choice(TIMES)
        if self.mode == "fmi3-cs":
            flags, last = [c_bool(), c_bool(), c_bool()], c_double()
            status = self.lib.fmi3DoStep(self.c, current, h, True, *[byref(f) for f in flags], byref(last))
            if status in (OK, WARNING):
                expect(math.isfinite(last.value), f"DoStep OK with lastSuccessfulTime {last.value}")
        elif self.mode == "fmi2-cs":
            status = self.lib.fmi2DoStep(self.c, current, h, 1)
        else:
            status = self.lib.fmi2SetTime(self.c, h)
            if status == OK:
                expect(math.isfinite(h), f"SetTime({h}) returned OK")
            return
        if status in (OK, WARNING):
            expect(h > 0 and math.isfinite(h) and math.isfinite(current + h), f"DoStep({current}, {h}) returned {status}")
            self.time = current + h

    def instantiate(self):
        if self.mode == "fmi3-cs":
            self.c = self.fmu.instantiate()
        else:
            self.c = self.fmu.instantiate(kind=1 if self.mode == "fmi2-cs" else 0)
        expect(self.c, "instantiation failed")

    def v2(self, name):
        return getattr(self.lib, ("fmi3" if self.mode == "fmi3-cs" else "fmi2") + name)

    def call(self):
        rng, lib, c = self.rng, self.lib, self.c
        op = rng.randrange(14)
        fmi3 = self.mode == "fmi3-cs"
        if op == 0:
            start = rng.choice(TIMES)
            if fmi3:
                status = lib.fmi3EnterInitializationMode(c, False, 0.0, start, False, 0.0)
            else:
                status = lib.fmi2SetupExperiment(c, 0, 0.0, start, 0, 0.0)
            if status == OK:
                expect(math.isfinite(start), f"start time {start} accepted")
                self.time = start
        elif op == 1 and not fmi3:
            lib.fmi2EnterInitializationMode(c)
        elif op == 2:
            self.v2("ExitInitializationMode")(c)
        elif op in (3, 4):
            refs = self.pick_refs(self.refs if rng.random() < 0.2 else self.reals)
            self.set_reals(refs, [rng.choice(VALUES) for _ in refs])
        elif op in (5, 6):
            self.get_reals(self.pick_refs(self.reals))
        elif op == 7:
            refs = self.pick_refs(self.booleans)
            out = (c_int * len(refs))() if not fmi3 else (c_bool * len(refs))()
            array = (c_uint * len(refs))(*refs)
            if fmi3:
                lib.fmi3GetBoolean(c, array, len(refs), out, len(refs))
            else:
                lib.fmi2GetBoolean(c, array, len(refs), out)
        elif op in (8, 9):
            self.step(rng.choice(STEPS))
        elif op == 10:
            state = c_void_p()
            if self.v2("GetFMUState" if fmi3 else "GetFMUstate")(c, byref(state)) == OK:
                self.states.append(state)
        elif op == 11 and self.states:
            state = rng.choice(self.states)
            self.v2("SetFMUState" if fmi3 else "SetFMUstate")(c, state)
            self.get_reals(self.reals)
        elif op == 12 and self.states:
            self.forge(rng.choice(self.states))
        elif op == 13:
            if rng.random() < 0.5 and self.states:
                state = self.states.pop(rng.randrange(len(self.states)))
                self.v2("FreeFMUState" if fmi3 else "FreeFMUstate")(c, byref(state))
            elif rng.random() < 0.5:
                self.v2("Reset")(c)
                self.time = 0.0
            else:
                self.v2("Terminate")(c)

    def forge(self, state):
        """Serializes a state, corrupts a few bytes, deserializes and uses it if accepted."""
        fmi3 = self.mode == "fmi3-cs"
        size = c_size_t()
        if self.v2("SerializedFMUStateSize" if fmi3 else "SerializedFMUstateSize")(self.c, state, byref(size)) != OK:
            return
        data = (c_char * size.value)()
        if self.v2("SerializeFMUState" if fmi3 else "SerializeFMUstate")(self.c, state, data, size) != OK:
            return
        raw = bytearray(data.raw)
        for _ in range(self.rng.randrange(0, 4)):
            raw[self.rng.randrange(len(raw))] = self.rng.randrange(256)
        buffer = (c_char * len(raw)).from_buffer_copy(bytes(raw))
        copy = c_void_p()
        status = self.v2("DeserializeFMUState" if fmi3 else "DeSerializeFMUstate")(self.c, buffer, len(raw), byref(copy))
        if status == OK:
            self.states.append(copy)
            self.v2("SetFMUState" if fmi3 else "SetFMUstate")(self.c, copy)
            self.get_reals(self.reals)


def run(fmu, mode, seed):
    """One sequence; raises Violation. Most start with a valid initialization, so that the
    random calls reach step mode too."""
    sequence = Sequence(fmu, random.Random(seed), mode)
    sequence.instantiate()
    if sequence.rng.random() < 0.7:
        lib, c = sequence.lib, sequence.c
        if mode == "fmi3-cs":
            expect(lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == OK, "EnterInitializationMode")
        else:
            expect(lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == OK, "SetupExperiment")
            expect(lib.fmi2EnterInitializationMode(c) == OK, "EnterInitializationMode")
        expect(sequence.v2("ExitInitializationMode")(c) == OK, "ExitInitializationMode")
    for _ in range(LENGTH):
        sequence.call()
    sequence.v2("FreeInstance")(sequence.c)


def main():
    mode, count = sys.argv[1], int(sys.argv[2])
    first = int(sys.argv[3]) if len(sys.argv) > 3 else 0
    from conftest import FMI2, FMI3

    # PSU6_FUZZ_FMU: another build of the FMU (to see that the fuzzer finds what it should).
    path = os.environ.get("PSU6_FUZZ_FMU") or (FMI3 if mode == "fmi3-cs" else FMI2)
    fmu = Fmi3(path) if mode == "fmi3-cs" else Fmi2(path)
    started = time.monotonic()
    for seed in range(first, first + count):
        pid = os.fork()
        if pid == 0:
            try:
                run(fmu, mode, seed)
                os._exit(0)
            except Violation as violation:
                print(f"{mode} seed {seed}: {violation}", flush=True)
                os._exit(3)
            except BaseException as error:  # noqa: BLE001 - the child reports anything
                print(f"{mode} seed {seed}: {type(error).__name__}: {error}", flush=True)
                os._exit(4)
        deadline = time.monotonic() + 10
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                break
            if time.monotonic() > deadline:
                os.kill(pid, 9)
                os.waitpid(pid, 0)
                print(f"{mode} seed {seed}: hangs (killed after 10 s)")
                sys.exit(1)
            time.sleep(0.001)
        if os.WIFSIGNALED(status):
            print(f"{mode} seed {seed}: crashed with signal {os.WTERMSIG(status)}")
            sys.exit(1)
        if os.WEXITSTATUS(status) != 0:
            sys.exit(1)
    print(f"{mode}: {count} sequences of {LENGTH} calls ({count * LENGTH} calls), no violation, "
          f"{time.monotonic() - started:.1f} s")


if __name__ == "__main__":
    main()
