"""Two campaigns side by side (`rascal evaluate --compare DIR_A DIR_B --out DIR_C`): what
variants are judged by. Per cell (scenario, and fault and variant where not the
default): missions with a collision and with a tip-over, and reachable goals reached,
as shares with Wilson 95% intervals; rocks per 10 minutes with a bootstrap 95%
interval of the mean; wall time; and the seeds whose outcome changed. Written as
compare.md and compare.png.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile
from rascal_nav.outputs import atomic, write_text

Z95 = 1.959963984540054
BOOTSTRAP_RESAMPLES = 4000


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float, float]:
    """The share and its Wilson score interval (Wilson 1927), sound at 0 and n too."""
    if n == 0:
        return (math.nan, math.nan, math.nan)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (p, max(0.0, centre - half), min(1.0, centre + half))


def bootstrap_mean(values, resamples: int = BOOTSTRAP_RESAMPLES, seed: int = 0):
    """The mean and its percentile bootstrap 95% interval (seeded: the same table twice)."""
    x = np.asarray(values, dtype=float)
    if len(x) == 0:
        return (math.nan, math.nan, math.nan)
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(resamples, len(x)))].mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return (float(x.mean()), float(lo), float(hi))


def _cell(r: dict) -> str:
    name = r["scenario"]
    if r.get("variant", "baseline") != "baseline":
        name += f" / {r['variant']}"
    if r.get("fault", "none") != "none":
        name += f" / {r['fault']}"
    return name


def _latest(results: list[dict]) -> dict:
    """(cell, seed) -> the mission's record (the last one stored, when run again)."""
    return {(_cell(r), r["seed"]): r for r in results if r.get("status", "done") == "done"}


def figures(rows: list[dict]) -> dict:
    n = len(rows)
    per10 = [600.0 / r["duration_s"] for r in rows]
    reached = sum(r["audit"]["goals_reached"] for r in rows)
    reachable = sum(r["audit"]["goals_reachable"] for r in rows)
    return {
        "missions": n,
        "collisions": wilson(sum(r["audit"]["contacts"] > 0 for r in rows), n),
        "contacts": sum(r["audit"]["contacts"] for r in rows),
        "tip_overs": wilson(sum(r["audit"]["tip_overs"] > 0 for r in rows), n),
        "goals": wilson(reached, reachable) + (reached, reachable),
        "rocks": bootstrap_mean(
            [r["rocks_collected"] * k for r, k in zip(rows, per10, strict=True)]
        ),
        "wall": float(np.mean([r["wall_clock_s"] * k for r, k in zip(rows, per10, strict=True)])),
    }


def _outcome(r: dict) -> tuple:
    a = r["audit"]
    return (
        a["contacts"],
        a["tip_overs"],
        a["goals_reached"],
        a["goals_reachable"],
        r["rocks_collected"],
    )


def _share(f) -> str:
    p, lo, hi = f[:3]
    return "-" if math.isnan(p) else f"{100 * p:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"


def compare(a: list[dict], b: list[dict], names=("A", "B")) -> tuple[str, list[dict]]:
    """The markdown and the per-cell figures of two campaigns' results."""
    la, lb = _latest(a), _latest(b)
    cells = list(dict.fromkeys(c for c, _ in la))
    common = [c for c in cells if any(k[0] == c for k in lb)]
    if not common:
        raise BadFile(
            f"{names[0]} and {names[1]} share no scenario (with its fault and variant): "
            "nothing to compare"
        )
    lines = [
        f"A: {names[0]}  \nB: {names[1]}  \n",
        "| cell | | missions | with a collision | with a tip-over | reachable goals reached "
        "| rocks / 10 min | wall s per 10 min |",
        "|---|---|---|---|---|---|---|---|",
    ]
    cells_out, changed = [], []
    for cell in common:
        seeds = sorted({s for c, s in la if c == cell} & {s for c, s in lb if c == cell})
        rows_a = [la[(cell, s)] for s in seeds]
        rows_b = [lb[(cell, s)] for s in seeds]
        fa, fb = figures(rows_a), figures(rows_b)
        cells_out.append({"cell": cell, "A": fa, "B": fb, "seeds": seeds})
        for side, f in (("A", fa), ("B", fb)):
            goals = f"{f['goals'][3]}/{f['goals'][4]} {_share(f['goals'])}"
            rocks = "{:.2f} [{:.2f}, {:.2f}]".format(*f["rocks"])
            shown = cell if side == "A" else ""
            lines.append(
                f"| {shown} | {side} | {f['missions']} | {_share(f['collisions'])} "
                f"| {_share(f['tip_overs'])} | {goals} | {rocks} | {f['wall']:.1f} |"
            )
        for s in seeds:
            oa, ob = _outcome(la[(cell, s)]), _outcome(lb[(cell, s)])
            if oa != ob:
                changed.append((cell, s, oa, ob))
    lines.append("")
    lines.append("Intervals are 95%: Wilson for shares, bootstrap of the mean for rocks; "
                 "only seeds run in both campaigns are compared.")  # fmt: skip
    lines.append("")
    if changed:
        lines.append(
            "Seeds whose outcome changed (contacts, tip-overs, goals reached/reachable, rocks):"
        )
        lines.append("")
        lines.append("| cell | seed | A | B |")
        lines.append("|---|---|---|---|")
        for cell, s, oa, ob in changed:
            fmt = "{} contacts, {} tip-overs, goals {}/{}, {} rocks"
            lines.append(f"| {cell} | {s} | {fmt.format(*oa)} | {fmt.format(*ob)} |")
    else:
        lines.append("No seed changed outcome.")
    return "\n".join(lines), cells_out


def plot(cells: list[dict], path: Path, names=("A", "B")) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_goals, ax_rocks) = plt.subplots(1, 2, figsize=(max(8, 1.6 * len(cells) + 4), 4.5))
    x = np.arange(len(cells))
    for k, (side, colour) in enumerate((("A", "tab:blue"), ("B", "tab:orange"))):
        off = (k - 0.5) * 0.38
        g = np.array([c[side]["goals"][:3] for c in cells]) * 100
        r = np.array([c[side]["rocks"] for c in cells])
        for ax, v in ((ax_goals, g), (ax_rocks, r)):
            err = np.nan_to_num(np.vstack([v[:, 0] - v[:, 1], v[:, 2] - v[:, 0]]))
            ax.bar(x + off, np.nan_to_num(v[:, 0]), 0.38, yerr=err, capsize=3, color=colour,
                   label=f"{side}: {names[k]}")  # fmt: skip
    ax_goals.set_ylabel("reachable goals reached [%] (Wilson 95%)")
    ax_goals.set_ylim(0, 105)
    ax_rocks.set_ylabel("rocks per 10 min (bootstrap 95%)")
    for ax in (ax_goals, ax_rocks):
        ax.set_xticks(x, [c["cell"] for c in cells], rotation=30, ha="right")
        ax.grid(axis="y", alpha=0.3)
    ax_goals.legend(loc="lower left", fontsize=8)
    fig.suptitle("campaign A against campaign B")
    fig.tight_layout()
    with atomic(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def write(a: Path, b: Path, out: Path) -> str:
    from rascal_nav.campaign import load_results

    names = (str(a), str(b))
    notes = []
    text, cells = compare(load_results(a, notes=notes), load_results(b, notes=notes), names)
    if notes:
        text += "\n\n" + "\n".join(f"Note: {n}." for n in notes)
    write_text(out / "compare.md", text + "\n")
    plot(cells, out / "compare.png", names)
    return text
