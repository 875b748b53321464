"""Directional and adjoint derivatives through fmpy: against central differences of the FMUs'
own outputs (and, for the elastic one, state derivatives) at random states, the adjoint against
the transpose, and ModelStructure's declared dependencies against the derivatives' sparsity."""

import ctypes
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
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


def declared_derivatives(path):
    """Per state derivative's name, the names its FMI 2 <Derivatives> entry lists."""
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    names = [v.get("name") for v in root.find("ModelVariables")]
    return {
        names[int(u.get("index")) - 1]: {names[int(d) - 1] for d in u.get("dependencies", "").split()}
        for u in root.find("ModelStructure").find("Derivatives")
    }


def test_elastic_derivatives_equal_central_differences_and_the_declared_sparsity(tmp_path):
    """FMI 2 model exchange, where the states are knowns too: at deflected states, the outputs'
    and the state derivatives' derivatives with respect to the states and the inputs."""
    path = FMU_DIR / "wind_tunnel_elastic.fmu"
    md = read_model_description(path)
    assert md.modelExchange.providesDirectionalDerivative and md.coSimulation.providesDirectionalDerivative
    vr = {v.name: v.valueReference for v in md.modelVariables}
    states = [v.name for v in md.modelVariables if v.name.startswith("actual_") and not v.name.endswith("_ddot")]
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    derivatives = [n for n in declared_derivatives(path)]
    unknowns, knowns = outputs + derivatives, states + INPUTS
    fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(path, unzipdir=tmp_path / "elastic"),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="d")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    rng = np.random.default_rng(12)
    values = random_inputs(rng)
    fmu.setReal([vr[n] for n in values], list(values.values()))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    x = (ctypes.c_double * 12)()
    fmu.getContinuousStates(x, 12)
    deflected = np.array(x) + np.concatenate([2e-5 * rng.normal(size=6), 1e-3 * rng.normal(size=6)])

    def at(state, inputs):
        fmu.setContinuousStates((ctypes.c_double * 12)(*state), 12)
        fmu.setReal([vr[n] for n in inputs], list(inputs.values()))
        return np.array(fmu.getReal([vr[n] for n in unknowns]))

    at(deflected, values)
    refs_unknown, refs_known = [vr[n] for n in unknowns], [vr[n] for n in knowns]
    analytic = np.array([fmu.getDirectionalDerivative(refs_unknown, [k], [1.0]) for k in refs_known]).T
    numeric = []
    for c, name in enumerate(knowns):
        if c < 12:
            h = 1e-6 * max(abs(deflected[c]), 1e-2)
            step = np.eye(12)[c] * h
            up, down = at(deflected + step, values), at(deflected - step, values)
        else:
            h = 1e-6 * max(abs(values[name]), 100.0 if name.startswith("load") else 1.0)
            up, down = at(deflected, {**values, name: values[name] + h}), at(deflected, {**values, name: values[name] - h})
        numeric.append((up - down) / (2 * h))
    at(deflected, values)
    numeric = np.array(numeric).T
    scale = np.maximum(np.abs(analytic).max(axis=1, keepdims=True), 1e-300)
    worst = float((np.abs(analytic - numeric) / scale).max())
    print(f"elastic: worst |∂ − central difference| {worst:.2e} of each unknown's largest derivative")
    assert worst < 1e-6
    declared = {**declared_dependencies(path), **declared_derivatives(path)}
    for o, unknown in enumerate(unknowns):
        moved = {knowns[c] for c in range(len(knowns)) if abs(analytic[o, c]) > 1e-13 * scale[o, 0]}
        assert moved == declared[unknown], f"{unknown}: declared {sorted(declared[unknown])}, moving {sorted(moved)}"
    fmu.terminate()
    fmu.freeInstance()
