"""Planner benchmark: rascal-nav beside its peers, in one process, on the same grids.

    .venv/bin/python benches/planners.py [--repeats 11] [--out runs/bench]

Grids: 1000 x 1000 uniform random costs 0..252, corner to corner; the same with about
20% of the cells in obstacle blobs; and MovingAI's Boston_0_1024 (mean per scenario
over an even sample). Peers: pyastar2d (8-connected; its cost is the sum of entered
weights with diagonal steps priced like side steps) and scikit-image's MCP_Geometric
(Dijkstra, edge cost L * (c_a + c_b) / 2). Each peer gets the same per-cell weights,
1 + c / 252, and obstacles as inf. Runs are interleaved and we quote medians and the
ratio of medians; peak memory is measured in a fresh subprocess per planner.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import rascal_nav

ROOT = Path(__file__).resolve().parents[1]
BOSTON = ROOT.parent / "shared" / "data" / "movingai" / "Boston_0_1024.map"


def uniform_grid(n=1000, seed=0):
    return np.random.default_rng(seed).integers(0, 253, (n, n), dtype=np.uint8)


def blob_grid(n=1000, seed=0, fraction=0.20):
    """Uniform random costs with obstacle discs until `fraction` of the cells are blocked,
    keeping the corners connected."""
    rng = np.random.default_rng(seed)
    while True:
        cells = rng.integers(0, 253, (n, n), dtype=np.uint8)
        yy, xx = np.ogrid[0:n, 0:n]
        blocked = np.zeros((n, n), bool)
        while blocked.mean() < fraction:
            r, c = rng.integers(0, n, 2)
            radius = rng.uniform(5, 40)
            blocked |= (yy - r) ** 2 + (xx - c) ** 2 < radius**2
        blocked[:20, :20] = blocked[-20:, -20:] = False
        cells[blocked] = 254
        try:
            rascal_nav.plan(cells, (0, 0), (n - 1, n - 1))
            return cells
        except rascal_nav.errors.NoPath:
            continue


def peer_weights(cells):
    w = 1.0 + cells.astype(np.float32) / 252.0
    w[cells >= 253] = np.inf
    return w


def planners(cells):
    """name -> zero-argument callable planning corner to corner on `cells`."""
    import pyastar2d
    from skimage.graph import MCP_Geometric

    n = cells.shape[0] - 1
    weights = peer_weights(cells)
    costmap = rascal_nav.Costmap(cells)

    def skimage_mcp():
        mcp = MCP_Geometric(weights)
        mcp.find_costs([(0, 0)], [(n, n)])
        return mcp.traceback((n, n))

    return {
        "rascal-nav": lambda: rascal_nav.plan(costmap, (0, 0), (n, n)),
        "rascal-nav, 2 threads": lambda: rascal_nav.plan(costmap, (0, 0), (n, n), threads=2),
        "rascal-nav one-way": lambda: rascal_nav.plan(costmap, (0, 0), (n, n), bidirectional=False),
        "pyastar2d": lambda: pyastar2d.astar_path(weights, (0, 0), (n, n), allow_diagonal=True),
        "scikit-image MCP_Geometric": skimage_mcp,
    }


def time_interleaved(funcs: dict, repeats: int) -> dict:
    for f in funcs.values():
        f()  # warm up
    times = {name: [] for name in funcs}
    for _ in range(repeats):
        for name, f in funcs.items():
            t0 = time.perf_counter()
            f()
            times[name].append(time.perf_counter() - t0)
    return {name: float(np.median(t)) * 1e3 for name, t in times.items()}


def wall_and_cpu(cells, repeats: int, busy: bool) -> dict:
    """The default (one thread) and two threads: median wall and CPU time [ms] per plan,
    quiet or with another process spinning on a core (as on a rover's computer)."""
    n = cells.shape[0] - 1
    costmap = rascal_nav.Costmap(cells)
    spinner = None
    if busy:
        spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        time.sleep(0.5)
    try:
        out = {}
        for threads in (1, 2):
            rascal_nav.plan(costmap, (0, 0), (n, n), threads=threads)
            wall, cpu = [], []
            for _ in range(repeats):
                w0, c0 = time.perf_counter(), time.process_time()
                rascal_nav.plan(costmap, (0, 0), (n, n), threads=threads)
                wall.append(time.perf_counter() - w0)
                cpu.append(time.process_time() - c0)
            out[threads] = (1e3 * float(np.median(wall)), 1e3 * float(np.median(cpu)))
        return out
    finally:
        if spinner is not None:
            spinner.kill()
            spinner.wait()


def boston(sample: int):
    import pyastar2d

    from rascal_nav import movingai

    grid = movingai.read_map(BOSTON)
    scenarios = movingai.read_scen(BOSTON.with_suffix(".map.scen"))
    picked = [scenarios[i] for i in np.linspace(0, len(scenarios) - 1, sample).astype(int)]
    costmap = grid.costmap
    planner = rascal_nav.Planner(cost_weight=0.0, unknown_cost=None)
    weights = np.where(grid.passable, 1.0, np.inf).astype(np.float32)
    out = {}
    for name, run in (
        ("rascal-nav", lambda s: planner.plan(costmap, s.start, s.goal)),
        (
            "pyastar2d",
            lambda s: pyastar2d.astar_path(weights, s.start, s.goal, allow_diagonal=True),
        ),
    ):
        t0 = time.perf_counter()
        for s in picked:
            run(s)
        out[name] = (time.perf_counter() - t0) / len(picked) * 1e3
    return out


PEAK_SNIPPET = """
import sys
sys.path.insert(0, {bench!r})
import planners as b

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) / 1024

cells = b.uniform_grid()
f = b.planners(cells)[{name!r}]
open("/proc/self/clear_refs", "w").write("5")  # resets the peak (VmHWM) to the current RSS
before = status("VmRSS")
f()
print(status("VmHWM") - before)
"""


def peak_memory_mb(name: str) -> float:
    code = PEAK_SNIPPET.format(bench=str(Path(__file__).parent), name=name)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--boston-sample", type=int, default=400)
    ap.add_argument("--out", default=str(ROOT / "runs" / "bench"))
    args = ap.parse_args()
    rows = {}
    for label, make in (("uniform 1000x1000", uniform_grid), ("20% blobs 1000x1000", blob_grid)):
        print(f"timing {label} ...", file=sys.stderr)
        rows[label] = time_interleaved(planners(make()), args.repeats)
    print("peak memory ...", file=sys.stderr)
    names = list(next(iter(rows.values())))
    peaks = {name: peak_memory_mb(name) for name in names}
    boston_ms = {}
    if BOSTON.exists():
        print("timing Boston_0_1024 ...", file=sys.stderr)
        boston_ms = boston(args.boston_sample)

    lines = [
        "| planner | uniform 1000x1000 [ms] | 20% blobs [ms] | peak memory added, uniform [MB] |",
        "|---|---|---|---|",
    ]
    for name in names:
        u, b = rows["uniform 1000x1000"][name], rows["20% blobs 1000x1000"][name]
        lines.append(f"| {name} | {u:.1f} | {b:.1f} | {peaks[name]:.0f} |")
    ours = {label: r["rascal-nav"] for label, r in rows.items()}
    lines += ["", "| ratio of medians (peer / rascal-nav) | uniform | 20% blobs |", "|---|---|---|"]
    for name in names[1:]:
        u = rows["uniform 1000x1000"][name] / ours["uniform 1000x1000"]
        b = rows["20% blobs 1000x1000"][name] / ours["20% blobs 1000x1000"]
        lines.append(f"| {name} | {u:.2f}x | {b:.2f}x |")
    if boston_ms:
        lines += [
            "",
            f"Boston_0_1024, mean per scenario over {args.boston_sample} scenarios: "
            + ", ".join(f"{k} {v:.2f} ms" for k, v in boston_ms.items())
            + f" (ratio {boston_ms['pyastar2d'] / boston_ms['rascal-nav']:.2f}x).",
        ]
    grid = uniform_grid()
    lines += ["", "Threads, uniform 1000x1000 (median wall / CPU per plan):", "",
              "| | 1 thread (default) [ms] | 2 threads [ms] |", "|---|---|---|"]  # fmt: skip
    for label, busy in (("quiet", False), ("another process on a core", True)):
        t = wall_and_cpu(grid, args.repeats, busy)
        lines.append(f"| {label} | {t[1][0]:.1f} / {t[1][1]:.1f} | {t[2][0]:.1f} / {t[2][1]:.1f} |")
    table = "\n".join(lines)
    print(table)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "planners.md").write_text(table + "\n")
    (out / "planners.json").write_text(
        json.dumps({"median_ms": rows, "peak_mb": peaks, "boston_mean_ms": boston_ms}, indent=1)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
