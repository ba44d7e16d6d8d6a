"""Standing still (issue 15, item 1): docs/benchmarks.md's table. The drives of
tests/test_standstill.py (rockyard without rocks: 40 s straight, a stop, a turn and a
straight; and a stop on rolling ground), `rascal localize` with zero-rate updates on and
off; heading RMSE over every row of trajectory.tum.

    .venv/bin/python benches/standstill.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

RASCAL = [sys.executable, "-m", "rascal_nav.cli"]
FLAT = ["--set", "world.rocks=0", "--set", "world.craters=0", "--set", "world.targets=0"]
DRIVES = [  # name, stop [s], seed, extra keys
    ("no stop", 0.0, 3, []),
    ("60 s stop", 60.0, 3, []),
    ("300 s stop", 300.0, 3, []),
    ("120 s stop on rolling ground (relief 3 m)", 120.0, 7, ["--set", "world.relief_m=3.0"]),
]


def main() -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from test_standstill import drive_with_a_stop

    print("| drive | heading RMSE, on | off | stood |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for k, (name, stop, seed, extra) in enumerate(DRIVES):
            duration = drive_with_a_stop(tmp / f"{k}.csv", stop)
            sim = tmp / f"sim{k}"
            subprocess.run([*RASCAL, "sim", "--scenario", "rockyard", "--seed", str(seed),
                            "--duration", str(duration), "--drive", str(tmp / f"{k}.csv"),
                            *FLAT, *extra, "--out", str(sim)], check=True,
                           capture_output=True)  # fmt: skip
            got = {}
            for mode in ("on", "off"):
                out = tmp / f"loc{k}{mode}"
                argv = [*RASCAL, "localize", str(sim / "log.mcap"), "--zero-rate-updates", mode]
                subprocess.run([*argv, "--out", str(out)], check=True, capture_output=True)
                got[mode] = json.loads((out / "metrics.json").read_text())
            print(f"| {name} | {got['on']['heading_rmse_deg']:.2f} deg | "
                  f"{got['off']['heading_rmse_deg']:.2f} deg | "
                  f"{got['on']['standing']['stood_s']:.1f} s |")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
