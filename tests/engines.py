"""Runs a psu6 FMU in a co-simulation engine, one engine per process (libcosim and Ecos each
bring their own FMI library, and a crash must not take pytest with it), and saves what the
engine reports as .npz:

    python engines.py libcosim|ecos SOURCE.fmu RIG.fmu OUT.npz
        the pitch source's pitch, pitch_dot, pitch_ddot connected to the rig's, 1 ms steps
        for STEPS steps; saved: time and the rig's outputs after each step
    python engines.py libcosim-ssp|ecos-ssp PACKAGE OUT.npz [PARAMETER_SET]
        the SSP package as the engine loads it (libcosim: a .ssp or .ssd file; Ecos: a .ssp
        and the set's name), one step with every input at zero; saved: each component's
        outputs and platform parameters
"""

import os
import sys

import numpy as np

STEP = 1e-3
STEPS = 1000
PITCH = ["pitch", "pitch_dot", "pitch_ddot"]
RECORDED = [f"F{i}" for i in range(1, 7)] + [f"L{i}" for i in range(1, 7)]
ELASTIC = [f"N{i}" for i in range(1, 7)] + ["pose_error_pitch"]
PLATFORM = ["platform_mass", "platform_com_x", "platform_Iyy"]


def libcosim_names(execution, slave):
    return {v.name.decode(): v.reference for v in execution.slave_variables(slave)}


def libcosim(source, rig, out):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=int(round(STEP * 1e9)))
    pitch = execution.add_local_slave(CosimLocalSlave(fmu_path=str(source), instance_name="source"))
    model = execution.add_local_slave(CosimLocalSlave(fmu_path=str(rig), instance_name="rig"))
    src, dst = libcosim_names(execution, pitch), libcosim_names(execution, model)
    for name in PITCH:
        assert execution.connect_real_variables(pitch, src[name], model, dst[name]) == 0
    recorded = RECORDED + [n for n in ELASTIC if n in dst]
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer)
    for name in recorded:
        observer.start_time_series(model, dst[name], CosimVariableType.REAL)
    assert execution.simulate_until(target_time=int(round(STEPS * STEP * 1e9)))
    result = {}
    for name in recorded:
        times, steps, values = observer.time_series_real_samples(model, dst[name], from_step=1, sample_count=STEPS)
        result["time"] = np.array(times) * 1e-9
        result[name] = np.array(values)
    # The instances freed here, not by the exit handlers (which main skips).
    del observer, execution
    np.savez(out, **result)


def ecos(source, rig, out):
    from ecospy import EcosSimulation, EcosSimulationStructure

    structure = EcosSimulationStructure()
    structure.add_model("source", str(source))
    structure.add_model("rig", str(rig))
    for name in PITCH:
        structure.make_real_connection(f"source::{name}", f"rig::{name}")
    with EcosSimulation(structure=structure, step_size=STEP) as simulation:
        simulation.init()
        recorded = list(RECORDED)
        try:
            simulation.get_real("rig::N1")
            recorded += ELASTIC
        except Exception:
            pass
        rows, times = [], []
        for _ in range(STEPS):
            simulation.step()
            times.append(simulation.get_time())
            rows.append([simulation.get_real(f"rig::{name}") for name in recorded])
        simulation.terminate()
    rows = np.array(rows)
    np.savez(out, time=np.array(times), **{name: rows[:, k] for k, name in enumerate(recorded)})


def components(names):
    return [c for c in ("rig", "elastic") if c in names]


def libcosim_ssp(package, out):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    # The step size from the package's own annotation.
    execution = CosimExecution.from_ssp_file(str(package))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
    assert execution.step(1)
    result = {}
    for component in components(slaves):
        names = libcosim_names(execution, slaves[component])
        wanted = [f"F{i}" for i in range(1, 7)] + PLATFORM
        for name, value in zip(wanted, observer.last_real_values(slaves[component], [names[n] for n in wanted])):
            result[f"{component}.{name}"] = value
    del observer, execution
    np.savez(out, **result)


def ecos_ssp(package, out, parameter_set=None):
    from ecospy import EcosSimulation

    with EcosSimulation(ssp_path=str(package), step_size=STEP) as simulation:
        simulation.init(parameter_set=parameter_set)
        simulation.step()
        result = {}
        for component in ("rig", "elastic"):
            try:
                simulation.get_real(f"{component}::F1")
            except Exception:
                continue
            for name in [f"F{i}" for i in range(1, 7)] + PLATFORM:
                result[f"{component}.{name}"] = simulation.get_real(f"{component}::{name}")
        simulation.terminate()
    np.savez(out, **result)


if __name__ == "__main__":
    engine, *args = sys.argv[1:]
    {"libcosim": libcosim, "ecos": ecos, "libcosim-ssp": libcosim_ssp, "ecos-ssp": ecos_ssp}[engine](*args)
    # Every instance is freed and the results are saved. The pitch source's library destructor
    # (pythonfmu 0.7.0, finalizePythonInterpreter) reads memory that the exit handlers have
    # freed before it (valgrind: "Invalid read ... inside a block free'd", allocated in
    # pythonfmu::createInstance), which now and then aborts the process at exit with glibc's
    # "corrupted double-linked list". Leave without running them.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
