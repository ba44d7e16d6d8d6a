"""The ``rascal`` command line.

    rascal plan MAP --start ROW,COL --goal ROW,COL --out DIR   plan on a costmap file
    rascal bench movingai MAP SCEN [--json]                    MovingAI optimality and speed

Bad input gets one line naming the problem and a non-zero exit, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile, RascalError

EXIT_USAGE = 2
EXIT_FAILED = 1


class CliError(Exception):
    """A problem with the command's input, reported as one line."""


def _two(convert, what: str):
    """An argparse type for two comma-separated numbers."""

    def parse(text: str):
        try:
            a, b = (convert(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        return a, b

    return parse


_cell = _two(int, "ROW,COL (two integers)")
_pair = _two(float, "X,Y (two numbers)")


def _unknown_cost(text: str) -> int | None:
    if text.lower() == "none":
        return None
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 0..252 or 'none', got {text!r}") from None


def cmd_plan(args: argparse.Namespace) -> int:
    import rascal_nav
    from rascal_nav.costmap_io import load_costmap
    from rascal_nav.plots import plot_costmap_path

    costmap = load_costmap(
        args.map, resolution=args.resolution or 1.0, origin=args.origin or (0, 0)
    )
    if args.resolution or args.origin:
        costmap = rascal_nav.Costmap(
            costmap.cells, args.resolution or costmap.resolution, args.origin or costmap.origin
        )
    plan = rascal_nav.plan(
        costmap,
        args.start,
        args.goal,
        cost_weight=args.cost_weight,
        lethal=args.lethal,
        unknown_cost=args.unknown_cost,
        diagonal=not args.four_connected,
        corner_cutting=args.corner_cutting,
        bidirectional=args.search == "both" if args.search != "auto" else None,
        shorten=args.shorten,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = {
        "map": str(args.map),
        "shape": list(costmap.shape),
        "resolution": costmap.resolution,
        "origin": list(costmap.origin),
        "start": list(args.start),
        "goal": list(args.goal),
        "cost": plan.cost,
        "length_m": plan.length_m,
        "expansions": plan.expansions,
        "cells": plan.cells.tolist(),
        "waypoints": plan.waypoints.tolist(),
    }
    if plan.shortened_cells is not None:
        result["shortened"] = {
            "cells": plan.shortened_cells.tolist(),
            "waypoints": plan.shortened_waypoints.tolist(),
            "cost": plan.shortened_cost,
        }
    (out / "plan.json").write_text(json.dumps(result, indent=1) + "\n")
    rows_down = Path(args.map).suffix.lower() == ".map"
    plot_costmap_path(
        out / "plan.png",
        costmap.cells,
        path_cells=plan.cells,
        shortened_cells=plan.shortened_cells,
        start=np.array(args.start),
        goal=np.array(args.goal),
        title=f"{Path(args.map).name}: cost {plan.cost:.2f}, {plan.expansions} expansions",
        rows_down=rows_down,
        resolution=costmap.resolution,
        origin=costmap.origin,
    )
    print(
        f"planned {len(plan.cells)} cells, cost {plan.cost:.3f}, length {plan.length_m:.2f} m, "
        f"{plan.expansions} expansions -> {out / 'plan.png'}, {out / 'plan.json'}"
    )
    return 0


def cmd_bench_movingai(args: argparse.Namespace) -> int:
    from rascal_nav import movingai
    from rascal_nav.progress import Progress

    grid = movingai.read_map(args.map)
    scenarios = movingai.read_scen(args.scen)
    if args.limit:
        scenarios = scenarios[: args.limit]
    if not scenarios:
        raise CliError(f"{args.scen}: no scenarios")
    for s in scenarios[:1]:
        if s.map_name != grid.name:
            print(
                f"rascal: warning: scenarios are for {s.map_name}, map is {grid.name}",
                file=sys.stderr,
            )
    progress = Progress(f"movingai {grid.name}", len(scenarios), enabled=not args.quiet)
    result = movingai.bench(grid, scenarios, progress=progress)
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        print(
            f"{grid.name}: {result.optimal}/{result.scenarios} optimal, "
            f"max |error| {result.max_abs_error:.2e}, mean {result.mean_ms:.3f} ms, "
            f"median {result.median_ms:.3f} ms"
        )
    return 0 if result.optimal == result.scenarios else EXIT_FAILED


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rascal", description="rascal-nav: rover navigation")
    sub = p.add_subparsers(dest="command", required=True)

    pl = sub.add_parser("plan", help="plan a least-cost path on a costmap file")
    pl.add_argument("map", help="costmap: MovingAI .map, uint8 .npy, or 8-bit grayscale .png")
    pl.add_argument("--start", type=_cell, required=True, help="start cell ROW,COL")
    pl.add_argument("--goal", type=_cell, required=True, help="goal cell ROW,COL")
    pl.add_argument("--out", required=True, help="output folder (plan.png, plan.json)")
    pl.add_argument(
        "--resolution", type=float, help="metres per cell (default: sidecar .json, else 1)"
    )
    pl.add_argument("--origin", type=_pair, help="world X,Y of cell (0,0)'s corner [m]")
    pl.add_argument(
        "--cost-weight", type=float, default=1.0, help="weight of cell cost vs distance"
    )
    pl.add_argument("--lethal", type=int, default=253, help="cells with cost >= this are blocked")
    pl.add_argument(
        "--unknown-cost",
        type=_unknown_cost,
        default=128,
        help="cost of unknown (255) cells, or 'none' to block them",
    )
    pl.add_argument("--four-connected", action="store_true", help="no diagonal moves")
    pl.add_argument(
        "--corner-cutting", action="store_true", help="allow diagonals past blocked corners"
    )
    pl.add_argument(
        "--search",
        choices=("auto", "one-way", "both"),
        default="auto",
        help="one-directional, bidirectional, or chosen per map",
    )
    pl.add_argument(
        "--shorten", action="store_true", help="also write a line-of-sight shortened path"
    )
    pl.set_defaults(run=cmd_plan)

    bench = sub.add_parser("bench", help="benchmarks")
    bench_sub = bench.add_subparsers(dest="suite", required=True)
    mai = bench_sub.add_parser("movingai", help="plan every scenario of a MovingAI .scen file")
    mai.add_argument("map", help=".map file")
    mai.add_argument("scen", help=".map.scen file")
    mai.add_argument("--json", action="store_true", help="print one JSON object")
    mai.add_argument("--limit", type=int, default=0, help="only the first N scenarios")
    mai.add_argument("--quiet", action="store_true", help="no progress on stderr")
    mai.set_defaults(run=cmd_bench_movingai)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (RascalError, BadFile, CliError) as e:
        print(f"rascal: error: {e}", file=sys.stderr)
        return EXIT_FAILED if not isinstance(e, (BadFile, CliError)) else EXIT_USAGE
    except (ValueError, TypeError, OSError) as e:
        print(f"rascal: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("rascal: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
