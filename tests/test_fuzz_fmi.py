"""The seeded FMI call-sequence fuzzer (tests/fuzz_fmi.py) over each interface: 3000 random
sequences of 40 calls, each in its own forked process."""

import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


@pytest.mark.parametrize("mode", ["fmi2-cs", "fmi2-me", "fmi3-cs"])
def test_random_call_sequences_find_no_violation(fmus, mode):
    result = subprocess.run([sys.executable, str(HERE / "fuzz_fmi.py"), mode, "3000"], cwd=HERE,
                            capture_output=True, text=True, timeout=600)
    print(result.stdout)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "3000 sequences of 40 calls" in result.stdout
