"""The seeded FMI call-sequence fuzzer (tests/fuzz_fmi.py) over each interface: 3000 random
sequences of 40 calls, each in its own forked process."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import FMU_DIR

HERE = Path(__file__).resolve().parent
ELASTIC = {"fmi2-cs": "wind_tunnel_elastic.fmu", "fmi2-me": "wind_tunnel_elastic.fmu", "fmi3-cs": "wind_tunnel_elastic_fmi3.fmu"}


@pytest.mark.parametrize("model", ["rigid", "elastic"])
@pytest.mark.parametrize("mode", ["fmi2-cs", "fmi2-me", "fmi3-cs"])
def test_random_call_sequences_find_no_violation(fmus, mode, model):
    environment = dict(os.environ)
    if model == "elastic":
        environment["PSU6_FUZZ_FMU"] = str(FMU_DIR / ELASTIC[mode])
    result = subprocess.run([sys.executable, str(HERE / "fuzz_fmi.py"), mode, "3000"], cwd=HERE, env=environment,
                            capture_output=True, text=True, timeout=600)
    print(result.stdout)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "3000 sequences of 40 calls" in result.stdout
