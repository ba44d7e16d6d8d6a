"""What `make run` and `rascal sim` cost the way a user runs them (issue 18): the
recorded 10-minute mission end to end (target at most 30 s, a log of at most 60 MB) and
`rascal sim --duration 600` end to end with its recording (target at least 40x real
time), each as a fresh process timed by the wall clock.

    .venv/bin/python benches/recording.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path


def timed(args) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "rascal_nav.cli", *args], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    return time.perf_counter() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        wall = timed(["run", "--scenario", "rockyard", "--seed", "1", "--duration", "600",
                      "--out", run, "--quiet"])  # fmt: skip
        size = (run / "log.mcap").stat().st_size / 1e6
        print(f"make run (rockyard seed 1, 600 s, recorded): {wall:.1f} s end to end (target "
              f"<= 30 s), log {size:.1f} MB (target <= 60 MB)")  # fmt: skip
        sim = Path(tmp) / "sim"
        wall = timed(["sim", "--duration", "600", "--out", sim, "--quiet"])
        size = (sim / "log.mcap").stat().st_size / 1e6
        print(f"rascal sim --duration 600 (every sensor, recorded): {wall:.1f} s end to end, "
              f"{600 / wall:.1f}x real time (target >= 40x), log {size:.1f} MB")  # fmt: skip


if __name__ == "__main__":
    main()
