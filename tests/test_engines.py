"""The FMUs in the co-simulation engines users run them in, next to a pitch-source FMU
(pythonfmu, tests/pitch_source.py): libcosim (DNV's Open Simulation Platform), Ecos and an
FMU container (fmucontainer) simulated by fmpy; and the SSP package as libcosim and Ecos load
it. Each engine runs in its own process (tests/engines.py).

What each engine feeds the rig at a step, against which the slider forces are compared:
- libcosim reads the outputs right after doStep, before it passes the source's new values:
  each reported row is the motion at the step's start extrapolated over the step, the --held
  reference (an input delay of one step, which the extrapolation makes O(h³) in the pose).
- Ecos passes the source's new values at the communication point before the outputs are read,
  so the FMU evaluates them where they are: the plain reference at the reported time.
- The container in sequential mode steps the source first, so the rig's step starts from the
  source's values at the step's end: a lead of one step, the --held reference one row on.
libcosim 0.0.6 crashes (SIGSEGV) on loading any FMI 3 FMU, so FMI 3 is run in Ecos only.
libcosim's FMI Library also logs "Start attribute is required for this causality, variability
and initial combination" for `time`: a bug of that FMI Library (fmi-library#21, fixed in
#129), the FMI 2 standard forbids a start value on the independent variable. Ecos prints
'Function "fmi3GetVersion" is not provided by this FMU.' on adding an FMI 3 FMU, which does
export it (it returns "3.0" through dlopen): its FMI library's placeholder, called before the
FMU's functions are loaded; the simulation is unaffected.
"""

import math
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import FMU_DIR, ROOT, reference_csv

ENGINES = Path(__file__).with_name("engines.py")
PAYLOAD = ROOT / "model" / "geometry" / "payloads" / "heavy_transport.toml"
SSP = FMU_DIR / "wind_tunnel.ssp"
SCHEMA = Path(__import__("fmpy.ssp", fromlist=["ssp"]).__file__).parent / "schema"
FORCES = [f"F{i}" for i in range(1, 7)]
POSITIONS = [f"L{i}" for i in range(1, 7)]
ELASTIC = {"fmi2": FMU_DIR / "wind_tunnel_elastic.fmu", "fmi3": FMU_DIR / "wind_tunnel_elastic_fmi3.fmu"}
PLATFORM_NAMES = ["platform_mass", "platform_com_x", "platform_com_y", "platform_com_z", "platform_Ixx",
                  "platform_Iyy", "platform_Izz", "platform_Ixy", "platform_Ixz", "platform_Iyz"]


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    from pythonfmu.builder import FmuBuilder

    out = tmp_path_factory.mktemp("source")
    return FmuBuilder.build_FMU(Path(__file__).with_name("pitch_source.py"), dest=out)


def run_engine(*args, check=True):
    """tests/engines.py in its own process; the saved arrays."""
    out = Path(args[-1] if not args[0].endswith("-ssp") else args[2])
    done = subprocess.run([sys.executable, str(ENGINES), *map(str, args)], capture_output=True, text=True, timeout=600)
    if check:
        assert done.returncode == 0, f"{args[0]} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        return dict(np.load(out))
    return done


def rows(result, reference, names, lead=0):
    """Worst relative difference of `names` from the reference rows at the reported times (+ lead rows)."""
    k = np.rint(np.asarray(result["time"]) / 1e-3).astype(int) + lead
    got = np.array([result[n] for n in names])
    want = np.array([reference[n][k] for n in names])
    return np.max(np.abs(got - want)) / np.max(np.abs(want))


def test_libcosim_runs_the_fmi2_fmu_one_step_behind_as_extrapolated(source, held_reference, tmp_path):
    result = run_engine("libcosim", source, FMU_DIR / "wind_tunnel.fmu", tmp_path / "libcosim.npz")
    assert len(result["time"]) == 1000 and np.isclose(result["time"][0], 1e-3)
    assert rows(result, held_reference, FORCES) < 1e-12
    assert rows(result, held_reference, POSITIONS) < 1e-12


@pytest.mark.parametrize("fmu", ["wind_tunnel.fmu", "wind_tunnel_fmi3.fmu"])
def test_ecos_runs_each_fmu_at_the_reported_time(source, reference, held_reference, tmp_path, fmu):
    result = run_engine("ecos", source, FMU_DIR / fmu, tmp_path / "ecos.npz")
    assert len(result["time"]) == 1000 and np.isclose(result["time"][-1], 1.0)
    assert rows(result, reference, FORCES) < 1e-12
    assert rows(result, reference, POSITIONS) < 1e-12
    # Not the held rows: Ecos does pass its inputs at the step's end (held accelerations
    # are O(h) off in the forces).
    assert rows(result, held_reference, FORCES) > 1e-4


def test_libcosim_0_0_6_crashes_on_fmi3_fmus(source, tmp_path):
    """If this fails, libcosim loads FMI 3 now: run the FMI 3 FMUs in it too."""
    done = run_engine("libcosim", source, FMU_DIR / "wind_tunnel_fmi3.fmu", tmp_path / "l3.npz", check=False)
    assert done.returncode == -11, (done.returncode, done.stderr[-2000:])


def replay(path, inputs_after_step, tolerance=None, step=1e-3, steps=1000, names=FORCES + [f"N{i}" for i in range(1, 7)]):
    """The call sequence of an engine, through fmpy's FMI 2 API: the pitch at each step's start
    (or, `inputs_after_step`, set again at its end before the outputs are read); the elastic
    FMU's `integrator_tolerance` if given."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="replay")
    a, w = math.radians(10.0), 2.0 * math.pi
    pitch = [vr["pitch"], vr["pitch_dot"], vr["pitch_ddot"]]
    command = lambda t: [a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t)]
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    if tolerance is not None:
        fmu.setReal([vr["integrator_tolerance"]], [tolerance])
    fmu.enterInitializationMode()
    fmu.setReal(pitch, command(0.0))
    fmu.exitInitializationMode()
    out = {n: [] for n in names}
    for k in range(steps):
        fmu.setReal(pitch, command(k * step))
        fmu.doStep(k * step, step)
        if inputs_after_step:
            fmu.setReal(pitch, command((k + 1) * step))
        for n, v in zip(names, fmu.getReal([vr[n] for n in names])):
            out[n].append(v)
    fmu.terminate()
    fmu.freeInstance()
    return {n: np.array(v) for n, v in out.items()}


@pytest.mark.parametrize("engine,version", [("libcosim", "fmi2"), ("ecos", "fmi2"), ("ecos", "fmi3")])
def test_the_elastic_fmu_runs_in_the_engines_as_through_the_c_api(source, tmp_path, engine, version):
    result = run_engine(engine, source, ELASTIC[version], tmp_path / "elastic.npz")
    # The same calls through fmpy: what the FMU computes for this engine's input timing.
    # Equal but for the integrator's own error: the source's time and sines differ from these
    # in the last bits, which can take a communication step in one integrator step or two.
    ecos = engine == "ecos"
    want, other = replay(ELASTIC["fmi2"], inputs_after_step=ecos), replay(ELASTIC["fmi2"], inputs_after_step=not ecos)
    for names in (FORCES, [f"N{i}" for i in range(1, 7)]):
        got, expected = np.array([result[n] for n in names]), np.array([want[n] for n in names])
        assert np.max(np.abs(got - expected)) / np.max(np.abs(expected)) < 3e-5, (engine, version, names)
    # The other engine's timing is far off.
    got, unlike = np.array([result[n] for n in FORCES]), np.array([other[n] for n in FORCES])
    assert np.max(np.abs(got - unlike)) / np.max(np.abs(unlike)) > 1e-4
    # And the default tolerance keeps its promise against a tight integration of the same
    # calls (the FMU at 1e-11, itself checked against the Newton–Euler model's Runge–Kutta
    # integration in fmu/src/elastic_cosimulation.rs).
    tight = replay(ELASTIC["fmi2"], inputs_after_step=ecos, tolerance=1e-11)
    exact = np.array([tight[n] for n in FORCES])
    assert np.max(np.abs(got - exact)) / np.max(np.abs(exact)) < 1e-4
    # The ripple is there: the elastic forces are not the rigid ones.
    assert np.ptp(result["N1"]) > 1.0


def test_a_container_of_source_and_rig_runs_in_fmpy_one_step_ahead(source, held_reference, tmp_path):
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    for path in (source, FMU_DIR / "wind_tunnel.fmu"):
        (fmus / path.name).write_bytes(Path(path).read_bytes())
    rules = ["rule;from_fmu;from_port;to_fmu;to_port", f"FMU;{Path(source).name};;;", "FMU;wind_tunnel.fmu;;;"]
    rules += [f"LINK;{Path(source).name};{n};wind_tunnel.fmu;{n}" for n in ["pitch", "pitch_dot", "pitch_ddot"]]
    rules += [f"OUTPUT;wind_tunnel.fmu;{n};;{n}" for n in FORCES + POSITIONS]
    (fmus / "pitch_rig.csv").write_text("\n".join(rules) + "\n")
    tool = Path(sys.executable).with_name("fmucontainer")
    done = subprocess.run([str(tool), "-container", "pitch_rig.csv:0.001", "-fmu-directory", str(fmus), "-no-auto-input",
                           "-no-auto-output", "-no-auto-link", "-sequential"], cwd=fmus, capture_output=True, text=True)
    container = fmus / "pitch_rig.fmu"
    assert container.exists(), done.stdout + done.stderr
    result = simulate_fmu(str(container), stop_time=1.0, step_size=1e-3, output_interval=1e-3, output=FORCES + POSITIONS)
    assert len(result) == 1001
    after_steps = {n: result[n][1:] for n in FORCES + POSITIONS}
    after_steps["time"] = result["time"][1:]
    assert rows(after_steps, held_reference, FORCES, lead=1) < 1e-12
    assert rows(after_steps, held_reference, POSITIONS, lead=1) < 1e-12


# The SSP package.

@pytest.fixture(scope="module")
def package(tmp_path_factory):
    if not SSP.exists():
        pytest.fail(f"build the FMUs first (bash tests/run.sh does): missing {SSP}")
    folder = tmp_path_factory.mktemp("ssp")
    with zipfile.ZipFile(SSP) as archive:
        archive.extractall(folder)
    if not (folder / "heavy_transport.ssd").exists():
        pytest.fail(f"{SSP} has no heavy_transport variant: build it with psu6 fmu --payload {PAYLOAD} (tests/run.sh does)")
    return folder


def home_forces(tmp_path, values=()):
    """F1..F6 of the numeric reference at home, at rest, with the platform parameters `values`."""
    settings = list(zip(PLATFORM_NAMES, values))
    reference = reference_csv(tmp_path / f"home{len(settings)}.csv", settings, held=False, amplitude=0)
    return np.array([reference[f"F{i}"][1] for i in range(1, 7)])


def heavy_values():
    platform = tomllib.loads(PAYLOAD.read_text())["platform"]
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = platform["inertia"]
    return [platform["mass"], *platform["com"], ixx, iyy, izz, ixy, ixz, iyz]


def test_every_system_structure_and_parameter_set_validates_against_the_ssp_1_0_schema(package):
    from lxml import etree

    files = {"SystemStructureDescription.xsd": sorted(package.glob("*.ssd")),
             "SystemStructureParameterValues.xsd": sorted(package.glob("resources/*.ssv"))}
    assert len(files["SystemStructureDescription.xsd"]) == 3 and len(files["SystemStructureParameterValues.xsd"]) == 2
    for schema_file, documents in files.items():
        schema = etree.XMLSchema(etree.parse(str(SCHEMA / schema_file)))
        for document in documents:
            assert schema.validate(etree.parse(str(document))), f"{document.name}: {schema.error_log}"


def test_the_packages_components_carry_the_fmus_inputs_and_outputs_with_their_units(package):
    from fmpy.ssp.ssd import read_ssd
    from lxml import etree

    ssd = read_ssd(str(SSP), validate=True)
    assert {c.name: c.source for c in ssd.system.elements} == {
        "rig": "resources/wind_tunnel.fmu", "elastic": "resources/wind_tunnel_elastic.fmu"}
    namespaces = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
                  "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
    tree = etree.parse(str(package / "SystemStructure.ssd"))
    defined = {u.get("name") for u in tree.findall("ssd:Units/ssc:Unit", namespaces)}
    for component in ("rig", "elastic"):
        element = tree.find(f"ssd:System/ssd:Elements/ssd:Component[@name='{component}']", namespaces)
        description = read_model_description(str(package / element.get("source")))
        types = {t.name: t.unit for t in description.typeDefinitions}
        want = [(v.name, v.causality, types.get(v.declaredType.name) if v.declaredType else None)
                for v in description.modelVariables if v.causality in ("input", "output")]
        got = [(c.get("name"), c.get("kind"), c[0].get("unit")) for c in element.findall("ssd:Connectors/ssd:Connector", namespaces)]
        assert got == want, component
        assert {unit for _, _, unit in got if unit} <= defined

def test_libcosim_loads_the_package_with_the_default_set_and_the_payload_variant(package, tmp_path):
    rig_own, heavy = home_forces(tmp_path), home_forces(tmp_path, heavy_values())
    assert np.max(np.abs(heavy - rig_own)) > 1.0, "the payload changes the forces"
    default = run_engine("libcosim-ssp", SSP, tmp_path / "default.npz")
    variant = run_engine("libcosim-ssp", package / "heavy_transport.ssd", tmp_path / "variant.npz")
    for result, want, mass in [(default, rig_own, 20.0), (variant, heavy, heavy_values()[0])]:
        got = np.array([result[f"rig.F{i}"] for i in range(1, 7)])
        assert np.max(np.abs(got - want)) / np.max(np.abs(want)) < 1e-9
        assert result["rig.platform_mass"] == result["elastic.platform_mass"] == mass
        # The elastic struts at their static equilibrium: within the deflection of the rigid forces.
        elastic = np.array([result[f"elastic.F{i}"] for i in range(1, 7)])
        assert np.max(np.abs(elastic - want)) / np.max(np.abs(want)) < 1e-4


@pytest.mark.parametrize("parameter_set", ["wind_tunnel", "heavy_transport"])
def test_ecos_chooses_each_parameter_set_by_name(package, tmp_path, parameter_set):
    want = home_forces(tmp_path, heavy_values() if parameter_set == "heavy_transport" else ())
    result = run_engine("ecos-ssp", SSP, tmp_path / "ecos.npz", parameter_set)
    got = np.array([result[f"rig.F{i}"] for i in range(1, 7)])
    assert np.max(np.abs(got - want)) / np.max(np.abs(want)) < 1e-9
    assert result["elastic.platform_Iyy"] == result["rig.platform_Iyy"]


def test_fmpy_runs_the_subsystem_variant_through_the_systems_own_connectors(package, held_reference, tmp_path):
    """fmpy's SSP runner reads only SystemStructure.ssd, so the package is repacked with
    Subsystem.ssd in its place. fmpy passes the system's connections after each step, and its
    connectors start at zero: row k is the motion of row k − 1 extrapolated over the step, the
    --held row k, from the second row on."""
    from fmpy.ssp.simulation import simulate_ssp

    repacked = tmp_path / "subsystem.ssp"
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(repacked, "w") as copy:
        for item in original.infolist():
            if item.filename != "SystemStructure.ssd":
                name = "SystemStructure.ssd" if item.filename == "Subsystem.ssd" else item.filename
                copy.writestr(name, original.read(item.filename))
    a, w = math.radians(10.0), 2.0 * math.pi
    pitch = {"pitch": lambda t: a * math.sin(w * t), "pitch_dot": lambda t: a * w * math.cos(w * t),
             "pitch_ddot": lambda t: -a * w * w * math.sin(w * t)}
    result = simulate_ssp(str(repacked), stop_time=0.2, step_size=1e-3, input=pitch)
    after_steps = {"time": result["time"][1:], **{n: result[n][1:] for n in FORCES + POSITIONS}}
    assert rows(after_steps, held_reference, FORCES) < 1e-12 and rows(after_steps, held_reference, POSITIONS) < 1e-12
    # The system's inputs reach both components, and the elastic component's outputs are the
    # system's too, under their own names (its forces start with the transient of fmpy's
    # inputs jumping from zero, so they are not compared with the rigid ones here).
    for name in pitch:
        assert np.array_equal(result[f"rig.{name}"], result[name]) and np.array_equal(result[f"elastic.{name}"], result[name])
    for i in range(1, 7):
        assert np.array_equal(result[f"elastic_F{i}"], result[f"elastic.F{i}"]) and np.array_equal(result[f"F{i}"], result[f"rig.F{i}"])
    assert np.all(np.isfinite(result["elastic_pose_error_pitch"])) and np.ptp(result["elastic_pose_error_pitch"]) > 0
