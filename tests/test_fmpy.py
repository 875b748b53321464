"""The FMUs through fmpy: validation, the paper's pitch case, platform parameters."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import OUTPUT_GROUPS, input_signal, reference_csv

ALL_OUTPUTS = [name for group in OUTPUT_GROUPS.values() for name in group]
MODES = [("fmi2", "CoSimulation"), ("fmi2", "ModelExchange"), ("fmi3", "CoSimulation"), ("fmi3", "ModelExchange")]


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_fmpy_validate_finds_no_problem(fmus, version):
    assert validate_fmu(str(fmus[version])) == []


@pytest.mark.parametrize("version", ["fmi2", "fmi3"])
def test_fmutool_check_is_clean(fmus, version):
    fmutool = Path(sys.executable).parent / "fmutool"
    run = subprocess.run([str(fmutool), "-input", str(fmus[version]), "-check"], capture_output=True, text=True)
    text = run.stdout + run.stderr
    assert run.returncode == 0, text
    levels = [line.split("|")[0].strip() for line in text.splitlines() if "|" in line]
    assert levels and all(level == "INFO" for level in levels), text
    assert "seems to be compliant with FMI-" in text and "No semantic error" in text, text


def simulate(fmus, version, fmi_type, reference, **options):
    return simulate_fmu(
        str(fmus[version]),
        fmi_type=fmi_type,
        input=input_signal(reference),
        output=ALL_OUTPUTS + ["reachable"],
        output_interval=1e-3,
        stop_time=2.0,
        **options,
    )


def worst_relative_error(result, expected, names):
    got = np.array([result[n] for n in names])
    want = np.array([expected[n] for n in names])
    return np.max(np.abs(got - want)) / np.max(np.abs(want))


def expected_rows(reference, held_reference, fmi_type):
    """What each result row must equal. fmpy sets the inputs at the start of each communication
    step; after a co-simulation step the outputs are those of that motion extrapolated to the
    step's end (the --held reference). Model exchange reads them where they are set."""
    return held_reference if fmi_type == "CoSimulation" else reference


@pytest.mark.parametrize("version,fmi_type", MODES)
def test_pitch_case_equals_the_numeric_reference(fmus, reference, held_reference, version, fmi_type):
    result = simulate(fmus, version, fmi_type, reference)
    assert len(result) == len(reference) == 2001
    expected = expected_rows(reference, held_reference, fmi_type)
    assert np.allclose(result["time"], reference["time"], rtol=0, atol=1e-9)
    assert result["reachable"].all()
    for group, names in OUTPUT_GROUPS.items():
        error = worst_relative_error(result, expected, names)
        assert error <= 1e-9, f"{version} {fmi_type} {group}: relative error {error:.3e}"
    # At the time they are reported: positions but for the O(h³) of the extrapolation, the
    # forces (acceleration held over the step) but for O(h).
    bounds = {"L": 1e-8, "L_dot": 1e-4, "L_ddot": 1e-2, "F": 1e-2}
    for group, names in OUTPUT_GROUPS.items():
        error = worst_relative_error(result, reference, names)
        assert error <= bounds[group], f"{version} {fmi_type} {group} at the same time: {error:.3e}"
    # The paper's symmetry: chains 1-3 mirror 4-6 under pure pitch.
    for i in range(1, 4):
        assert np.allclose(result[f"F{i}"], result[f"F{i + 3}"], rtol=1e-12, atol=1e-9)


SETTINGS = [("platform_mass", 31.5), ("platform_com_x", -0.02), ("platform_com_z", 0.04), ("platform_Iyy", 2.6), ("platform_Ixz", -0.11)]


@pytest.mark.parametrize("version,fmi_type", MODES)
def test_platform_parameters_change_the_forces_as_the_reference_says(fmus, reference, tmp_path, version, fmi_type):
    held = fmi_type == "CoSimulation"
    changed = reference_csv(tmp_path / "changed.csv", SETTINGS, held=held)
    default = reference_csv(tmp_path / "default.csv", held=held)
    result = simulate(fmus, version, fmi_type, reference, start_values=dict(SETTINGS))
    error = worst_relative_error(result, changed, OUTPUT_GROUPS["F"])
    assert error <= 1e-9, f"relative error {error:.3e}"
    # ... and the change is real: the default platform's forces differ.
    assert worst_relative_error(result, default, OUTPUT_GROUPS["F"]) > 1e-3
