import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"


def data_dir(sub: str) -> Path:
    """A folder of ../shared/data, or skip the test with a clear message."""
    path = DATA / sub
    if not path.is_dir():
        pytest.skip(f"reference data {path} is not present (see ../shared/data/README.md)")
    return path


def rascal(*args, check=False) -> subprocess.CompletedProcess:
    """Runs the `rascal` CLI in this interpreter; output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "rascal_nav.cli", *map(str, args)],
        capture_output=True,
        text=True,
        check=check,
    )


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


# The fuzz suite (tests/test_fuzz.py) draws new examples on a developer's machine and the
# same ones in CI, so that a landing never depends on the draw.
try:
    import os

    from hypothesis import settings

    settings.register_profile("ci", derandomize=True, database=None)
    if os.environ.get("CI"):
        settings.load_profile("ci")
except ImportError:  # the fuzz tests skip themselves without hypothesis
    pass
