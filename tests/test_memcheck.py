"""valgrind memcheck of a whole FMI call sequence in C (tests/c/memcheck_sequence.c) for each
interface: instantiate, initialize, 50 steps, directional (FMI 3: and adjoint) derivatives, FMU
states (one freed, two left for FreeInstance), serialize and deserialize, free. No invalid access, no definitely
or indirectly lost byte, and no instruction valgrind cannot decode (an AVX build can have one),
there or anywhere in the library (by its disassembly)."""

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from conftest import FMI2, FMI3, FMU_DIR

HERE = Path(__file__).resolve().parent
ELASTIC2, ELASTIC3 = FMU_DIR / "wind_tunnel_elastic.fmu", FMU_DIR / "wind_tunnel_elastic_fmi3.fmu"
CASES = [("fmi2-cs", FMI2, "binaries/linux64/wind_tunnel.so"), ("fmi2-me", FMI2, "binaries/linux64/wind_tunnel.so"),
         ("fmi3-cs", FMI3, "binaries/x86_64-linux/wind_tunnel.so"), ("fmi3-me", FMI3, "binaries/x86_64-linux/wind_tunnel.so"),
         ("fmi2-cs", ELASTIC2, "binaries/linux64/wind_tunnel_elastic.so"), ("fmi2-me", ELASTIC2, "binaries/linux64/wind_tunnel_elastic.so"),
         ("fmi3-cs", ELASTIC3, "binaries/x86_64-linux/wind_tunnel_elastic.so"),
         ("fmi3-me", ELASTIC3, "binaries/x86_64-linux/wind_tunnel_elastic.so")]
IDS = [f"{mode}-{'elastic' if 'elastic' in member else 'rigid'}" for mode, _, member in CASES]


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    if shutil.which("valgrind") is None:
        if os.environ.get("PSU6_REQUIRE_FMUS"):
            pytest.fail("valgrind is missing (tests/run.sh installs it)")
        pytest.skip("valgrind is not installed")
    binary = tmp_path_factory.mktemp("memcheck") / "sequence"
    subprocess.run(["cc", "-O1", "-Wall", "-Werror", "-o", str(binary), str(HERE / "c" / "memcheck_sequence.c"), "-ldl"],
                   check=True)
    return binary


@pytest.mark.parametrize("mode,fmu,member", CASES, ids=IDS)
def test_a_call_sequence_is_memcheck_clean(sequence, tmp_path, mode, fmu, member):
    library = tmp_path / "fmu.so"
    with zipfile.ZipFile(fmu) as archive:
        library.write_bytes(archive.read(member))
    description = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    command = ["valgrind", "-q", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect", "--error-exitcode=99",
               str(sequence), mode, str(library), description.guid, str(vr["pitch"]), str(vr["pitch_dot"]), str(vr["F1"])]
    result = subprocess.run(command, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-4000:]


BINARIES = sorted({(fmu, member) for _, fmu, member in CASES})


@pytest.mark.parametrize("fmu,member", BINARIES, ids=[Path(m).name for _, m in BINARIES])
def test_no_instruction_valgrind_cannot_decode_anywhere(tmp_path, fmu, member):
    """The runs above cover the paths they take; this covers all code: valgrind 3.19 (Debian 12)
    stops with SIGILL at `vmovq xmm, xmm` in its 66 0F D6 encoding, which an AVX build can
    contain (the singular vectors' reflection once did)."""
    if shutil.which("objdump") is None:
        if os.environ.get("PSU6_REQUIRE_FMUS"):
            pytest.fail("objdump (binutils) is missing")
        pytest.skip("objdump is not installed")
    library = tmp_path / "fmu.so"
    with zipfile.ZipFile(fmu) as archive:
        library.write_bytes(archive.read(member))
    listing = subprocess.run(["objdump", "-d", str(library)], capture_output=True, text=True, check=True).stdout
    undecodable = [line.strip() for line in listing.splitlines()
                   if re.search(r"\t(c5 ..|c4 .. ..) d6 .. +\tvmovq +%xmm\d+,%xmm\d+", line)]
    assert "vzeroupper" in listing, "no AVX code found: the check would pass vacuously"
    assert not undecodable, undecodable[:5]
