"""Shared fixtures: the built FMUs and the Rust numeric reference of the pitch case."""

import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"
FMI2 = FMU_DIR / "wind_tunnel.fmu"
FMI3 = FMU_DIR / "wind_tunnel_fmi3.fmu"
SKEW_GEOMETRY = ROOT / "codegen" / "equations" / "tests" / "skew_rig.toml"
SKEW_FMI2 = ROOT / "target" / "fmu-skew" / "skew_rig.fmu"
SKEW_FMI3 = ROOT / "target" / "fmu-skew" / "skew_rig_fmi3.fmu"

POSE = ["x", "y", "z", "roll", "pitch", "yaw"]
LOAD = ["load_Fx", "load_Fy", "load_Fz", "load_Mx", "load_My", "load_Mz"]
INPUTS = POSE + [p + "_dot" for p in POSE] + [p + "_ddot" for p in POSE] + LOAD
OUTPUT_GROUPS = {
    "L": [f"L{i}" for i in range(1, 7)],
    "L_dot": [f"L{i}_dot" for i in range(1, 7)],
    "L_ddot": [f"L{i}_ddot" for i in range(1, 7)],
    "F": [f"F{i}" for i in range(1, 7)],
}


@pytest.fixture(scope="session")
def fmus():
    missing = [p for p in (FMI2, FMI3) if not p.exists()]
    if missing:
        pytest.fail(f"build the FMUs first (bash tests/run.sh does): missing {missing}")
    return {"fmi2": FMI2, "fmi3": FMI3}


def reference_csv(path, settings=(), geometry=None, held=False, amplitude=None):
    """Runs the Rust numeric (Newton-Euler) reference and loads its CSV; `held`: each row for
    the previous row's motion extrapolated over the step, what co-simulation reports;
    `amplitude` of the pitch in degrees (0: the home pose at rest)."""
    command = ["cargo", "run", "--quiet", "--release", "--locked", "-p", "psu6-model", "--bin", "psu6-reference", "--", "--out", str(path)]
    if held:
        command.append("--held")
    if amplitude is not None:
        command += ["--amplitude", repr(amplitude)]
    if geometry is not None:
        command += ["--geometry", str(geometry)]
    for name, value in settings:
        command += ["--set", f"{name}={value!r}"]
    subprocess.run(command, cwd=ROOT, check=True)
    return np.genfromtxt(path, delimiter=",", names=True)


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    return reference_csv(tmp_path_factory.mktemp("reference") / "pitch.csv")


@pytest.fixture(scope="session")
def held_reference(tmp_path_factory):
    return reference_csv(tmp_path_factory.mktemp("reference") / "pitch_held.csv", held=True)


def input_signal(reference):
    """fmpy's input array: every FMU input, from the reference's columns (load zero)."""
    signal = np.zeros(len(reference), dtype=[("time", float)] + [(name, float) for name in INPUTS])
    signal["time"] = reference["time"]
    for name in POSE + [p + "_dot" for p in POSE] + [p + "_ddot" for p in POSE]:
        signal[name] = reference[name]
    return signal
