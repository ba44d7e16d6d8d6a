"""Campaign engines side by side (issue 16): the same 10-mission campaign one mission at
a time, on the local process pool (every core), and as Ray tasks on a local 2-CPU head.

- the pool against one at a time: the speed-up (asked: at least 1.8x on 2 cores);
- Ray against the pool: its overhead per mission (the wall time it adds, over the
  missions), as a share of one 10-minute mission's wall time (asked: at most 2%).

    .venv/bin/python benches/campaigns.py [--missions 10] [--duration 120]

The Ray head runs in a network namespace of its own (unshare -n, as root), where its
node's address is loopback: without one the Ray figures are skipped.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RASCAL = [sys.executable, "-m", "rascal_nav.cli", "evaluate", "--quiet"]


def campaign_args(missions: int, duration: float, out: Path) -> list[str]:
    return [*RASCAL, "--scenarios", "moon", "--seeds", str(missions), "--duration",
            str(duration), "--out", str(out)]  # fmt: skip


def timed(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def on_ray(argv: list[str]) -> float | None:
    """The campaign as Ray tasks on a fresh 2-CPU head; the wall time of `rascal
    evaluate` alone (connect, submit, wait, store), not the head's start."""
    from rascal_nav.campaign import on_ray as engine

    if not engine.namespace_available():
        return None
    timer = (
        "import subprocess, sys, time; t = time.perf_counter(); "
        "subprocess.run(sys.argv[1:], check=True, stdout=subprocess.DEVNULL); "
        "print(time.perf_counter() - t)"
    )
    r = engine.with_private_head([sys.executable, "-c", timer, *argv, "--ray", "auto"])
    if r.returncode:
        print(f"  ray: failed ({r.stderr.strip().splitlines()[-1:]})")
        return None
    return float(r.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--missions", type=int, default=10)
    ap.add_argument("--duration", type=float, default=120.0)
    args = ap.parse_args()
    n = args.missions
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        serial = timed([*campaign_args(n, args.duration, tmp / "serial"), "--jobs", "1"])
        pool = timed(campaign_args(n, args.duration, tmp / "pool"))
        ray = on_ray(campaign_args(n, args.duration, tmp / "ray"))
        pool_results = json.loads((tmp / "pool" / "results.json").read_text())
        walls = [r["wall_clock_s"] for r in pool_results]
    per_mission = sum(walls) / len(walls)
    ten_minutes = per_mission * 600.0 / args.duration  # one 10-minute mission's wall time
    print(f"campaign of {n} moon missions of {args.duration:.0f} s ({per_mission:.1f} s "
          f"wall each, so {ten_minutes:.1f} s per 10-minute mission):")  # fmt: skip
    print(f"  one at a time     {serial:6.1f} s")
    print(
        f"  process pool      {pool:6.1f} s  -> {serial / pool:.2f}x one at a time (asked >= 1.8x)"
    )
    if ray is None:
        print("  ray               skipped (needs unshare -n and the ray extra)")
    else:
        overhead = (ray - pool) / n
        share = 100 * overhead / ten_minutes
        print(f"  ray (2-CPU head)  {ray:6.1f} s  -> {overhead:+.2f} s per mission against the "
              f"pool, {share:+.1f}% of a 10-minute mission (asked <= 2%)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
