"""FMUs regenerated for another geometry (the asymmetric test rig, built by tests/run.sh with
`psu6 fmu --geometry codegen/equations/tests/skew_rig.toml --out target/fmu-skew`)."""

import subprocess

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import FMI2, ROOT, SKEW_FMI2, SKEW_FMI3, SKEW_GEOMETRY, reference_csv
from test_fmpy import OUTPUT_GROUPS, simulate, worst_relative_error


@pytest.fixture(scope="module")
def skew_fmus():
    missing = [p for p in (SKEW_FMI2, SKEW_FMI3) if not p.exists()]
    if missing:
        pytest.fail(f"build the skew-rig FMUs first (bash tests/run.sh does): missing {missing}")
    return {"fmi2": SKEW_FMI2, "fmi3": SKEW_FMI3}


def test_regenerated_fmus_validate_and_have_their_own_token(skew_fmus):
    for path in skew_fmus.values():
        assert validate_fmu(str(path)) == []
    skew, default = read_model_description(str(SKEW_FMI2)), read_model_description(str(FMI2))
    assert skew.modelName == "skew_rig" and skew.coSimulation.modelIdentifier == "skew_rig"
    assert skew.guid != default.guid
    starts = {v.name: float(v.start) for v in skew.modelVariables if v.name.startswith("platform_")}
    assert starts["platform_mass"] == 14.0 and starts["platform_Ixy"] == 0.05


@pytest.mark.parametrize("version,fmi_type", [("fmi2", "CoSimulation"), ("fmi2", "ModelExchange"), ("fmi3", "CoSimulation")])
def test_regenerated_fmu_equals_that_rigs_numeric_reference(skew_fmus, tmp_path, version, fmi_type):
    reference = reference_csv(tmp_path / "skew.csv", geometry=SKEW_GEOMETRY)
    result = simulate(skew_fmus, version, fmi_type, reference)
    held = fmi_type == "CoSimulation"
    expected = reference_csv(tmp_path / "skew_held.csv", geometry=SKEW_GEOMETRY, held=True) if held else reference
    for group, names in OUTPUT_GROUPS.items():
        error = worst_relative_error(result, expected, names)
        assert error <= 1e-9, f"{group}: relative error {error:.3e}"


def test_native_simulation_of_another_rig_equals_its_reference(tmp_path):
    """`psu6 simulate --geometry` for a rig other than its own builds psu6 for that rig in a
    target folder of its own (target/rigs/skew_rig) and runs it, never replacing itself."""
    psu6 = ROOT / "target" / "release" / "psu6"
    before = psu6.stat().st_mtime_ns
    command = [str(psu6), "simulate", "--geometry", str(SKEW_GEOMETRY), "--out", str(tmp_path)]
    subprocess.run(command, cwd=ROOT, check=True)
    assert psu6.stat().st_mtime_ns == before, "the running program was rebuilt"
    assert (ROOT / "target" / "rigs" / "skew_rig" / "release" / "psu6").exists()
    result = np.genfromtxt(tmp_path / "skew_rig_pitch.csv", delimiter=",", names=True)
    reference = reference_csv(tmp_path / "skew.csv", geometry=SKEW_GEOMETRY)
    for group, names in OUTPUT_GROUPS.items():
        error = worst_relative_error(result, reference, names)
        assert error <= 1e-9, f"{group}: relative error {error:.3e}"
