#!/usr/bin/env bash
# Runs every test of psu6 on a fresh machine: installs what the tests need, builds the FMUs,
# then runs the Rust tests, the regeneration test and the fmpy tests.
set -euo pipefail
cd "$(dirname "$0")/.."

# libclang: the `fmi` importer crate (the FMU's importer tests and the CLI's `importer` feature)
# generates its bindings with bindgen. debootstrap: an old Linux to load the FMUs in. valgrind:
# memcheck of whole FMI call sequences. libtbb12: the Ecos co-simulation engine links it.
missing=()
ldconfig -p | grep -q 'libclang[-.0-9]*\.so' || missing+=(libclang-dev)
command -v debootstrap >/dev/null || missing+=(debootstrap)
command -v valgrind >/dev/null || missing+=(valgrind)
ldconfig -p | grep -q 'libtbb\.so\.12' || missing+=(libtbb12)
if [ ${#missing[@]} -gt 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
fi

# Debian 11 (glibc 2.31) as a root filesystem, made once (tests/test_old_glibc.py).
OLD_ROOT="$PWD/target/old-root/bullseye"
if [ ! -x "$OLD_ROOT/usr/bin/ldd" ]; then
    rm -rf "$OLD_ROOT.partial"
    debootstrap --variant=minbase bullseye "$OLD_ROOT.partial" >/dev/null
    mkdir -p "$(dirname "$OLD_ROOT")" && mv "$OLD_ROOT.partial" "$OLD_ROOT"
fi
export PSU6_OLD_ROOT="$OLD_ROOT"

# Python: fmpy and friends, and zig with cargo-zigbuild (portable FMU binaries), pinned, in a
# project venv.
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -r tests/requirements.txt

# The FMUs of the default rig (target/fmu), used by the fmpy tests and the importer tests, and
# its SSP package with a second payload (the engine tests choose between them).
cargo run --release --locked --bin psu6 -- fmu --geometry model/geometry/wind_tunnel.toml --out target/fmu \
    --payload model/geometry/payloads/heavy_transport.toml

# Rust: model, generator, generated code against the numeric reference, FMU core, importer, CLI
# (the tests that need the built FMUs fail here instead of skipping).
export PSU6_REQUIRE_FMUS=1
cargo test --workspace --release --locked --all-features

# Regeneration for another geometry, end to end: its FMUs (checked by the fmpy tests below), and
# the generated crate rebuilt through PSU6_GEOMETRY and checked against that rig's numeric model.
SKEW="$PWD/codegen/equations/tests/skew_rig.toml"
cargo run --release --locked --bin psu6 -- fmu --geometry "$SKEW" --out target/fmu-skew
PSU6_GEOMETRY="$SKEW" cargo test --release --locked --workspace --all-features --test against_model

# The FMUs through fmpy, fmutool, ctypes and the co-simulation engines (libcosim, Ecos, a container),
# a test per core at a time (each test stands alone).
.venv/bin/python -m pytest -q -n auto tests
