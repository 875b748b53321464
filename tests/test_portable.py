"""The FMU binaries load on the Linux machines users have: glibc 2.17 symbols at most, only
glibc's and libgcc's libraries, only the FMI functions exported, no build path inside, and the
same bytes from any checkout."""

import os
import re
import shutil
import subprocess
import zipfile

import pytest

from conftest import FMI2, FMI3, ROOT

BINARIES = {FMI2: "binaries/linux64/wind_tunnel.so", FMI3: "binaries/x86_64-linux/wind_tunnel.so"}
# glibc 2.17 keeps pthread and dl in libraries of their own; all of these are part of glibc or GCC.
ALLOWED_NEEDED = {"libc.so.6", "libm.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2", "libpthread.so.0", "libdl.so.2"}


@pytest.fixture(scope="module", params=list(BINARIES), ids=["fmi2", "fmi3"])
def binary(request, tmp_path_factory):
    with zipfile.ZipFile(request.param) as fmu:
        data = fmu.read(BINARIES[request.param])
    path = tmp_path_factory.mktemp("binary") / "fmu.so"
    path.write_bytes(data)
    return path


def tool(*command):
    return subprocess.run(command, check=True, capture_output=True, text=True).stdout


def version_tuple(text):
    return tuple(int(part) for part in text.split("."))


def test_glibc_symbols_are_at_most_2_17(binary):
    versions = set(re.findall(r"GLIBC_([0-9.]+)", tool("objdump", "-T", str(binary))))
    assert versions, "the library uses glibc"
    newest = max(versions, key=version_tuple)
    assert version_tuple(newest) <= (2, 17), f"needs GLIBC_{newest}"


def test_only_glibc_and_libgcc_are_needed(binary):
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", tool("readelf", "-d", str(binary))))
    assert "libc.so.6" in needed and needed <= ALLOWED_NEEDED, needed


def test_only_fmi_functions_are_exported(binary):
    exported = [line.split()[-1] for line in tool("nm", "-D", "--defined-only", str(binary)).splitlines()]
    assert len(exported) > 50
    others = [name for name in exported if not name.startswith(("fmi2", "fmi3"))]
    assert others == [], others


def test_stripped_and_free_of_build_paths(binary):
    assert "no symbols" in subprocess.run(["nm", str(binary)], capture_output=True, text=True).stderr
    data = binary.read_bytes()
    for path in {str(ROOT), os.path.expanduser("~"), "/work/"}:
        assert path.encode() not in data, f"{path} is in the binary"


def test_the_same_geometry_gives_the_same_fmus_from_another_checkout(tmp_path):
    """A copy of the sources in another folder, built with its own target folder."""
    copy = tmp_path / "elsewhere" / "psu6"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True).stdout
    for name in filter(None, files.decode().split("\0")):
        if (ROOT / name).is_file():
            (copy / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, copy / name)
    environment = dict(os.environ, PATH=f"{ROOT / '.venv' / 'bin'}{os.pathsep}{os.environ['PATH']}")
    environment.pop("CARGO_TARGET_DIR", None)
    subprocess.run(["cargo", "run", "--quiet", "--release", "--locked", "--bin", "psu6", "--", "fmu"],
                   cwd=copy, env=environment, check=True)
    for fmu in (FMI2, FMI3):
        rebuilt = copy / "target" / "fmu" / fmu.name
        # Compared as a bool with the differing members named: pytest's own diff of two
        # 600 kB byte strings would take it most of an hour.
        same = rebuilt.read_bytes() == fmu.read_bytes()
        assert same, f"{fmu.name} differs when built in {copy}: {differing_members(fmu, rebuilt)}"


def differing_members(a, b):
    """The members whose bytes differ between two zip files, or that only one has."""
    with zipfile.ZipFile(a) as za, zipfile.ZipFile(b) as zb:
        names = sorted(set(za.namelist()) | set(zb.namelist()))
        read = lambda z, n: z.read(n) if n in z.namelist() else None
        return [n for n in names if read(za, n) != read(zb, n)] or "the same members, another zip layout"
