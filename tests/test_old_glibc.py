"""The FMI 2 FMU loads and steps on an old Linux: a C master (tests/c/old_glibc_step.c, built
for glibc 2.17 with zig) inside a Debian 11 root filesystem (glibc 2.31, older than the 2.35 the
native build needs), run with chroot. tests/run.sh makes the root with debootstrap and names it
in PSU6_OLD_ROOT."""

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from conftest import FMI2, POSE, ROOT

HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def old_root():
    root = os.environ.get("PSU6_OLD_ROOT")
    if not root:
        if os.environ.get("PSU6_REQUIRE_FMUS"):
            pytest.fail("PSU6_OLD_ROOT is not set (tests/run.sh makes the old root filesystem)")
        pytest.skip("no old root filesystem: PSU6_OLD_ROOT is not set (tests/run.sh makes one)")
    return Path(root)


def harness_output(command):
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return [float(line) for line in result.stdout.split()]


def test_the_fmu_steps_under_glibc_2_31_as_on_this_machine(old_root, reference, held_reference):
    version = re.search(r"(\d+)\.(\d+)", subprocess.run(["chroot", str(old_root), "ldd", "--version"],
                                                        capture_output=True, text=True, check=True).stdout)
    assert (int(version[1]), int(version[2])) == (2, 31), version[0]
    work = old_root / "psu6-test"
    work.mkdir(exist_ok=True)
    zig = [sys.executable, "-m", "ziglang", "cc", "-target", "x86_64-linux-gnu.2.17", "-O2"]
    subprocess.run(zig + [str(HERE / "c" / "old_glibc_step.c"), "-o", str(work / "harness"), "-ldl"], check=True)
    with zipfile.ZipFile(FMI2) as fmu:
        (work / "wind_tunnel.so").write_bytes(fmu.read("binaries/linux64/wind_tunnel.so"))
    description = read_model_description(str(FMI2))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    row = reference[500]
    names = POSE + [p + "_dot" for p in POSE] + [p + "_ddot" for p in POSE]
    forces = [f"F{i}" for i in range(1, 7)]
    arguments = [f"{vr[n]}={float(row[n])!r}" for n in names] + [f"?{vr[f]}" for f in forces]
    inside = harness_output(["chroot", str(old_root), "/psu6-test/harness", "/psu6-test/wind_tunnel.so",
                             description.guid] + arguments)
    outside = harness_output([str(work / "harness"), str(work / "wind_tunnel.so"), description.guid] + arguments)
    assert inside == outside
    # After the step from row 500's time: that motion extrapolated over the step (row 501 of
    # the --held reference).
    expected = held_reference[501]
    scale = max(abs(expected[f]) for f in forces)
    for f, got in zip(forces, inside):
        assert abs(got - expected[f]) <= 1e-9 * scale, f"{f}: {got} vs {expected[f]}"
