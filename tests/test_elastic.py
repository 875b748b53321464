"""The elastic-strut FMUs through fmpy and the C API: validation, the pitch case in
co-simulation and model exchange against a tight integration, FMU states, invalid inputs."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import FMU_DIR, INPUTS
from fmi_ctypes import OK, WARNING, Fmi2, Fmi3

ELASTIC = {"fmi2": FMU_DIR / "wind_tunnel_elastic.fmu", "fmi3": FMU_DIR / "wind_tunnel_elastic_fmi3.fmu"}
FORCES = [f"F{i}" for i in range(1, 7)]
TENSIONS = [f"N{i}" for i in range(1, 7)]
POSE_ERRORS = ["pose_error_" + a for a in ["x", "y", "z", "roll", "pitch", "yaw"]]
DURATION = 1.0


@pytest.fixture(scope="module")
def elastic():
    missing = [p for p in ELASTIC.values() if not p.exists()]
    if missing:
        pytest.fail(f"build the FMUs first (bash tests/run.sh does): missing {missing}")
    return ELASTIC


def pitch_input(step=1e-3):
    """The paper's pitch case, 10° at 1 Hz, as fmpy input samples."""
    t = np.arange(0.0, DURATION + step / 2, step)
    signal = np.zeros(len(t), dtype=[("time", float)] + [(name, float) for name in INPUTS])
    w, a = 2 * np.pi, np.radians(10.0)
    signal["time"], signal["pitch"], signal["pitch_dot"], signal["pitch_ddot"] = t, a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)
    return signal


def run(path, fmi_type="CoSimulation", step=1e-3, **options):
    return simulate_fmu(str(path), fmi_type=fmi_type, input=pitch_input(step), output=FORCES + TENSIONS + POSE_ERRORS + ["reachable"],
                        output_interval=step, stop_time=DURATION, **options)


@pytest.fixture(scope="module")
def tight(elastic):
    """The FMU's own co-simulation at integrator_tolerance 1e-11 (itself checked against the
    Newton–Euler model's Runge–Kutta integration in fmu/src/elastic_cosimulation.rs)."""
    return run(elastic["fmi2"], start_values={"integrator_tolerance": 1e-11})


def mismatch(result, reference, names):
    got = np.array([result[n] for n in names])
    want = np.array([reference[n] for n in names])
    return np.max(np.abs(got - want)) / np.max(np.abs(want))


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_the_elastic_fmus_validate_and_fmutool_is_clean(elastic, version):
    assert validate_fmu(str(elastic[version])) == []
    fmutool = Path(sys.executable).parent / "fmutool"
    run_ = subprocess.run([str(fmutool), "-input", str(elastic[version]), "-check"], capture_output=True, text=True)
    text = run_.stdout + run_.stderr
    assert run_.returncode == 0 and "No semantic error" in text, text
    assert all(line.split("|")[0].strip() == "INFO" for line in text.splitlines() if "|" in line), text


def test_the_model_description_declares_states_and_parameters(elastic):
    md = read_model_description(str(elastic["fmi2"]))
    assert len(md.derivatives) == 12
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states[:2] == ["actual_x", "actual_y"] and states[-1] == "actual_yaw_dot"
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert float(start["strut_stiffness"]) == pytest.approx(2.1e11 * 2.3e-4 / 1.4, rel=1e-15)
    assert float(start["strut_damping"]) == 200.0 and float(start["integrator_tolerance"]) == 1e-5
    assert md.guid != read_model_description(str(FMU_DIR / "wind_tunnel.fmu")).guid


@pytest.mark.parametrize("version,fmi_type", [("fmi2", "CoSimulation"), ("fmi3", "CoSimulation")])
def test_the_pitch_case_reproduces_the_tight_integration(elastic, tight, version, fmi_type):
    result = run(elastic[version], fmi_type)
    assert result["reachable"].all()
    errors = {name: mismatch(result, tight, group) for name, group in [("F", FORCES), ("N", TENSIONS), ("pose error", POSE_ERRORS)]}
    print(f"{version} {fmi_type}: " + ", ".join(f"{k} {v:.2e}" for k, v in errors.items()) + " of their largest")
    assert errors["F"] <= 1e-4 and errors["N"] <= 1e-4 and errors["pose error"] <= 1e-3, errors
    # The paper's symmetry: mirror chains carry equal forces, the platform stays in its plane,
    # but for the rounding the integrator's stage weights (up to ±207) carry.
    for i in range(1, 4):
        assert np.max(np.abs(result[f"F{i}"] - result[f"F{i + 3}"])) <= 1e-6 * np.max(np.abs(result["F1"]))
    assert np.max(np.abs(result["pose_error_y"])) < 2e-12


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_model_exchange_with_cvode_converges_to_the_co_simulation(elastic, version):
    """fmpy sets the inputs at communication points only; between them the FMU extrapolates the
    commanded motion, as in co-simulation. Each new sample changes the commanded acceleration by
    O(h), which rings the struts, and CVode, integrating past a communication point before the
    next inputs arrive, places those kicks slightly otherwise than the co-simulation steps do:
    the ripple then differs by O(h), while the quasi-static response agrees."""
    errors = []
    for step in [1e-3, 2e-4]:
        tight = run(elastic["fmi2"], step=step, start_values={"integrator_tolerance": 1e-11})
        result = run(elastic[version], "ModelExchange", step=step, solver="CVode", relative_tolerance=1e-10)
        assert result["reachable"].all()
        errors.append((mismatch(result, tight, FORCES), mismatch(result, tight, POSE_ERRORS)))
        print(f"{version} model exchange, inputs every {step} s: F {errors[-1][0]:.2e}, pose error {errors[-1][1]:.2e} of their largest")
    assert errors[0][0] < 5e-3 and errors[1][0] < 1e-3 and errors[1][0] < errors[0][0] / 3
    assert errors[1][1] < 1e-4


def test_fmu_states_hold_the_continuous_states(elastic):
    fmu = Fmi2(elastic["fmi2"])
    c = fmu.initialized(pitch_dot=0.5)
    lib = fmu.library
    import ctypes
    t = 0.0
    for _ in range(50):
        assert fmu.set(c, pitch_ddot=3.0) == OK and lib.fmi2DoStep(c, t, 1e-3, 1) == OK
        t += 1e-3
    state = ctypes.c_void_p()
    assert lib.fmi2GetFMUstate(c, ctypes.byref(state)) == OK
    size = ctypes.c_size_t()
    assert lib.fmi2SerializedFMUstateSize(c, state, ctypes.byref(size)) == OK
    data = (ctypes.c_char * size.value)()
    assert lib.fmi2SerializeFMUstate(c, state, data, size.value) == OK

    def ten_steps(start):
        for k in range(10):
            assert lib.fmi2DoStep(c, start + k * 1e-3, 1e-3, 1) == OK
        return fmu.get(c, *FORCES, "actual_pitch", "actual_pitch_dot")[1]

    first = ten_steps(t)
    assert lib.fmi2SetFMUstate(c, state) == OK
    assert ten_steps(t) == first, "the saved state replays the same steps bit for bit"
    restored = ctypes.c_void_p()
    assert lib.fmi2DeSerializeFMUstate(c, data, size.value, ctypes.byref(restored)) == OK
    assert lib.fmi2SetFMUstate(c, restored) == OK
    assert ten_steps(t) == first
    assert first[-1] != 0.5, "the state moved"


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_invalid_inputs_warn_and_never_give_nan_with_ok(elastic, version):
    fmu = Fmi2(elastic[version]) if version == "fmi2" else Fmi3(elastic[version])
    c = fmu.initialized(pitch=0.05)
    t = [0.0]

    def step():
        if version == "fmi2":
            status = fmu.library.fmi2DoStep(c, t[0], 1e-3, 1)
            t[0] += 1e-3
        else:
            status, t[0] = fmu.do_step(c, t[0], 1e-3)
        return status

    assert step() == OK
    status, before = fmu.get(c, *FORCES, *POSE_ERRORS)
    assert status == OK and fmu.reachable(c)
    for bad in [{"roll_dot": math.nan}, {"z": 5.0}, {"load_Fx": math.inf}]:
        assert fmu.set(c, **bad) == OK
        assert step() == WARNING
        status, after = fmu.get(c, *FORCES, *POSE_ERRORS)
        assert status == WARNING and all(math.isfinite(v) for v in after) and not fmu.reachable(c)
        name = next(iter(bad))
        assert (name in fmu.log_text()) or ("unreachable" in fmu.log_text()), fmu.log_text()
        assert fmu.set(c, **{k: 0.0 for k in bad}) == OK
        assert step() == OK and fmu.reachable(c)
