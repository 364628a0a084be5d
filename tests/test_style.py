import subprocess
import sys

from tests.conftest import ROOT


def test_the_code_passes_ruff_under_the_committed_rules():
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "."], cwd=ROOT, capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stdout + out.stderr
