#!/usr/bin/env bash
# Runs every test of psu6 on a fresh machine: installs what the tests need, builds the FMUs,
# then runs the Rust tests, the regeneration test and the fmpy tests.
set -euo pipefail
cd "$(dirname "$0")/.."

# libclang: the `fmi` importer crate (the FMU's importer tests and the CLI's `importer` feature)
# generates its bindings with bindgen.
if ! ldconfig -p | grep -q 'libclang[-.0-9]*\.so'; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libclang-dev
fi

# Python: fmpy and friends, pinned, in a project venv.
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -m pip freeze | grep -qx 'FMPy==0.3.32'; then
    python3 -m venv .venv
    .venv/bin/python -m pip install -q --disable-pip-version-check -r tests/requirements.txt
fi

# The FMUs of the default rig (target/fmu), used by the fmpy tests and the importer tests.
cargo run --release --locked --bin psu6 -- fmu --geometry model/geometry/wind_tunnel.toml --out target/fmu

# Rust: model, generator, generated code against the numeric reference, FMU core, importer, CLI.
cargo test --workspace --release --locked --all-features

# Regeneration for another geometry, end to end: its FMUs (checked by the fmpy tests below), and
# the generated crate rebuilt through PSU6_GEOMETRY and checked against that rig's numeric model.
SKEW="$PWD/codegen/equations/tests/skew_rig.toml"
cargo run --release --locked --bin psu6 -- fmu --geometry "$SKEW" --out target/fmu-skew
PSU6_GEOMETRY="$SKEW" cargo test --release --locked --workspace --all-features --test against_model

# The FMUs through fmpy, fmutool and ctypes.
.venv/bin/python -m pytest -q tests
