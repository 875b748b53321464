"""Directional and adjoint derivatives through fmpy: against central differences of the FMU's
own outputs at random states, the adjoint against the transpose, and ModelStructure's declared
dependencies against the derivatives' sparsity."""

import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import FMU_DIR, INPUTS, OUTPUT_GROUPS

OUTPUTS = [name for group in OUTPUT_GROUPS.values() for name in group] + ["jacobian_condition"]
SPANS = {"": 0.02, "_dot": 0.1, "_ddot": 1.0}


def random_inputs(rng):
    values = {}
    for name in INPUTS:
        if name.startswith("load_F"):
            values[name] = rng.uniform(-300, 300)
        elif name.startswith("load_M"):
            values[name] = rng.uniform(-60, 60)
        else:
            suffix = "_ddot" if name.endswith("_ddot") else "_dot" if name.endswith("_dot") else ""
            angle = name.split("_")[0] in ("roll", "pitch", "yaw")
            values[name] = rng.uniform(-1, 1) * SPANS[suffix] * (5 if angle else 1)
    return values


class Fmu:
    """One initialized co-simulation instance, inputs set and outputs read by name."""

    def __init__(self, path, tmp_path):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        unzipped = extract(path, unzipdir=tmp_path / path.stem)
        cls = FMU3Slave if self.md.fmiVersion.startswith("3") else FMU2Slave
        identifier = self.md.coSimulation.modelIdentifier
        guid = self.md.instantiationToken if cls is FMU3Slave else self.md.guid
        self.fmu = cls(guid=guid, unzipDirectory=unzipped, modelIdentifier=identifier, instanceName="d")
        self.fmi3 = cls is FMU3Slave
        self.fmu.instantiate()
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, values):
        refs = [self.vr[n] for n in values]
        (self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal)(refs, list(values.values()))

    def get(self, names):
        refs = [self.vr[n] for n in names]
        return np.array((self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal)(refs))

    def jacobian(self):
        """∂(OUTPUTS)/∂(INPUTS) by one directional derivative per input."""
        unknowns, knowns = [self.vr[n] for n in OUTPUTS], [self.vr[n] for n in INPUTS]
        columns = [self.fmu.getDirectionalDerivative(unknowns, [k], [1.0]) for k in knowns]
        return np.array(columns).T

    def central_differences(self, values):
        columns = []
        for name in INPUTS:
            h = 1e-6 * max(abs(values[name]), 100.0 if name.startswith("load") else 1.0)
            plus, minus = dict(values), dict(values)
            plus[name] += h
            minus[name] -= h
            self.set(plus)
            up = self.get(OUTPUTS)
            self.set(minus)
            down = self.get(OUTPUTS)
            columns.append((up - down) / (2 * h))
        self.set(values)
        return np.array(columns).T

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(params=["wind_tunnel.fmu", "wind_tunnel_fmi3.fmu"])
def rigid(request, tmp_path):
    fmu = Fmu(FMU_DIR / request.param, tmp_path)
    yield fmu
    fmu.close()


def declared_dependencies(path):
    """Per output name, the input names its ModelStructure entry lists (at run time)."""
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    if root.get("fmiVersion").startswith("3"):
        by_vr = {int(v.get("valueReference")): v.get("name") for v in root.find("ModelVariables")}
        return {
            by_vr[int(u.get("valueReference"))]: {by_vr[int(d)] for d in u.get("dependencies", "").split()}
            for u in root.find("ModelStructure").findall("Output")
        }
    names = [v.get("name") for v in root.find("ModelVariables")]
    return {
        names[int(u.get("index")) - 1]: {names[int(d) - 1] for d in u.get("dependencies", "").split()}
        for u in root.find("ModelStructure").find("Outputs")
    }


def test_derivatives_equal_central_differences_and_the_declared_sparsity(rigid):
    rng = np.random.default_rng(4)
    nonzero = np.zeros((len(OUTPUTS), len(INPUTS)), dtype=bool)
    worst = 0.0
    for _ in range(8):
        values = random_inputs(rng)
        rigid.set(values)
        analytic, numeric = rigid.jacobian(), rigid.central_differences(values)
        scale = np.maximum(np.abs(analytic).max(axis=1, keepdims=True), 1e-300)
        worst = max(worst, float((np.abs(analytic - numeric) / scale).max()))
        nonzero |= np.abs(analytic) > 1e-13 * scale
    print(f"worst |∂ − central difference| {worst:.2e} of each output's largest derivative")
    assert worst < 1e-6
    path = FMU_DIR / ("wind_tunnel_fmi3.fmu" if rigid.fmi3 else "wind_tunnel.fmu")
    declared = declared_dependencies(path)
    for o, output in enumerate(OUTPUTS):
        moved = {INPUTS[u] for u in range(len(INPUTS)) if nonzero[o, u]}
        assert moved == declared[output], f"{output}: declared {sorted(declared[output])}, moving {sorted(moved)}"


def test_the_adjoint_is_the_transpose(tmp_path):
    fmu = Fmu(FMU_DIR / "wind_tunnel_fmi3.fmu", tmp_path)
    fmu.set(random_inputs(np.random.default_rng(8)))
    unknowns, knowns = [fmu.vr[n] for n in OUTPUTS], [fmu.vr[n] for n in INPUTS]
    jacobian = fmu.jacobian()
    rng = np.random.default_rng(1)
    for _ in range(5):
        seed = rng.normal(size=len(OUTPUTS))
        adjoint = np.array(fmu.fmu.getAdjointDerivative(unknowns, knowns, list(seed), nSensitivity=len(knowns)))
        expected = jacobian.T @ seed
        assert np.abs(adjoint - expected).max() <= 1e-12 * np.abs(jacobian.T).max() * np.abs(seed).sum()
    fmu.close()


def test_the_elastic_fmu_declares_none_and_refuses(tmp_path):
    path = FMU_DIR / "wind_tunnel_elastic.fmu"
    md = read_model_description(path)
    assert not md.coSimulation.providesDirectionalDerivative
    assert read_model_description(FMU_DIR / "wind_tunnel.fmu").coSimulation.providesDirectionalDerivative
    fmu = Fmu(path, tmp_path)
    with pytest.raises(Exception, match="-3|3|Error|error"):
        fmu.fmu.getDirectionalDerivative([fmu.vr["F1"]], [fmu.vr["x"]], [1.0])
    fmu.close()
