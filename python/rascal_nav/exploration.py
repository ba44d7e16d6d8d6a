"""Exploration that finds rocks: where the camera has looked, and where to look next.

The rocks are found by the camera, so exploration is over what the camera has covered,
not over the LIDAR's map (which sees 270 degrees and farther): `CameraCoverage` marks the
ground the camera's view has swept, out to the range within which a sighting confirms a
rock (classifier.SEARCHED_RANGE_M), and not behind mapped ground that hides it (a crater's
rim, a crest); `CameraCoverage.next_view` picks the place to go next,
the most ground never looked at around a candidate per metre of the way to it (a greedy
next-best-view, after Yamauchi's frontiers weighed by their information gain). Places
the rover could not reach are not proposed again.
"""

from __future__ import annotations

import math

import numpy as np

#: Cell of the coverage grid [m]: about what a camera frame's footprint resolves far out.
COVERAGE_CELL_M = 1.0
#: Candidate places to look from, on a square grid of this spacing [m] inside the site.
CANDIDATE_SPACING_M = 2.0
#: A candidate's gain: the ground never looked at within this distance of it [m], along
#: either axis (where the camera, turned there, confirms what it sees).
GAIN_RADIUS_M = 6.0
#: Places nearer than this are not worth a goal of their own (each goal costs a turn and
#: a sweep): the camera covers them on the way.
MIN_STEP_M = 4.0
#: The way to a place costs as if it were this much longer [m] (the turn and sweep at its
#: start): gain / (distance + this) ranks the candidates.
GOAL_OVERHEAD_M = 5.0
#: A line of sight to a cell is sampled every SIGHT_STEP_M [m]; mapped ground more than
#: SIGHT_CLEARANCE_M above it hides the cell. The line ends ROCK_TOP_M above the cell's
#: ground (a rock shows its top first), on the plane under the rover where no ground is
#: mapped there yet (inside a crater past its rim the LIDAR has not seen the floor either).
SIGHT_STEP_M, SIGHT_CLEARANCE_M, ROCK_TOP_M = 0.5, 0.05, 0.1
#: Proposals abandoned within this distance [m] of a failed one are skipped.
FAILED_RADIUS_M = 3.0
#: Candidates with less ground than this never looked at around them [m^2] are not worth
#: a visit.
MIN_GAIN_M2 = 10.0


def view_worth(gain_m2, way_m):
    """What a place to look from is worth: its ground never looked at per metre of the
    way there, the turn and sweep at its start counted as GOAL_OVERHEAD_M more."""
    return gain_m2 / (way_m + GOAL_OVERHEAD_M)


class CameraCoverage:
    """The ground the camera has looked at, on a grid over the square site of half-size
    `half_size_m` centred on the map frame's origin (cells outside are never proposed)."""

    def __init__(self, half_size_m: float, near_m: float, far_m: float, fov_rad: float):
        self.half = float(half_size_m)
        self.n = max(1, int(math.ceil(2 * self.half / COVERAGE_CELL_M)))
        self.seen = np.zeros((self.n, self.n), dtype=bool)
        self.near, self.far, self.half_fov = float(near_m), float(far_m), 0.5 * float(fov_rad)
        centres = -self.half + (np.arange(self.n) + 0.5) * COVERAGE_CELL_M
        self._cx, self._cy = np.meshgrid(centres, centres)  # [row, col]: y along rows
        self.failed: list[tuple[float, float]] = []

    def look(self, x: float, y: float, heading: float, heights=None, eye_z: float = 0.0) -> None:
        """The camera at (x, y) facing `heading` looked at the ground of its view.

        With `heights(xs, ys)` (the mapped ground's heights, NaN where none is mapped) and
        the camera's height `eye_z` in the same frame, cells whose line of sight passes
        below mapped ground are not marked: the camera did not see them."""
        r0, r1, c0, c1 = self._box(x, y, self.far)
        if r0 >= r1 or c0 >= c1:
            return
        dx, dy = self._cx[r0:r1, c0:c1] - x, self._cy[r0:r1, c0:c1] - y
        rng = np.hypot(dx, dy)
        off = np.abs((np.arctan2(dy, dx) - heading + math.pi) % (2 * math.pi) - math.pi)
        view = (rng >= self.near) & (rng <= self.far) & (off <= self.half_fov)
        if heights is not None and view.any():
            view[view] = self._in_sight(x, y, dx[view], dy[view], rng[view], heights, eye_z)
        self.seen[r0:r1, c0:c1] |= view

    def _in_sight(self, x, y, dx, dy, rng, heights, eye_z) -> np.ndarray:
        """Whether each cell (offsets dx, dy at range rng from the camera) is in sight:
        no mapped ground on the line to it stands SIGHT_CLEARANCE_M above the line."""
        ground_under = heights(np.array([x]), np.array([y]))[0]
        plane = ground_under if np.isfinite(ground_under) else eye_z - 1.0
        target = heights(x + dx, y + dy)
        target = np.where(np.isfinite(target), target, plane) + ROCK_TOP_M
        steps = np.arange(SIGHT_STEP_M, self.far, SIGHT_STEP_M)
        share = steps[None, :] / rng[:, None]  # along each line, (cells, samples)
        along = share < 1.0 - 0.5 * SIGHT_STEP_M / rng[:, None]
        sx, sy = x + share * dx[:, None], y + share * dy[:, None]
        line_z = eye_z + share * (target - eye_z)[:, None]
        ground = heights(sx.ravel(), sy.ravel()).reshape(sx.shape)
        with np.errstate(invalid="ignore"):
            hidden = along & (ground > line_z + SIGHT_CLEARANCE_M)
        return ~hidden.any(axis=1)

    def covered_share(self) -> float:
        return float(self.seen.mean())

    def fail(self, x: float, y: float) -> None:
        """A proposal at (x, y) could not be reached: none is made near it again."""
        self.failed.append((float(x), float(y)))

    def next_view(
        self, here, margin_m: float, usable=None, way=None, plans: int = 0
    ) -> tuple[float, float] | None:
        """The place to look from next: of the candidates at least MIN_STEP_M from `here`
        and `margin_m` inside the site, the one with the most ground never looked at in
        the square of half-side GAIN_RADIUS_M round it per metre of the way (plus
        GOAL_OVERHEAD_M); `usable(x, y)` may veto one (a lethal cell). None when no
        candidate gains MIN_GAIN_M2.

        The way is straight unless `way(x, y)` gives its metres (a plan's, None where no
        plan reaches it): then the best `plans` candidates by the straight way are ranked
        by theirs (the straight line bounds a plan from below, nearly: a plan ends within
        the goal's slack; so the search stops at the first candidate whose straight score
        is under the best planned one); past them
        the best planned is taken, or, none planned, the best left as it is."""
        span = self.half - margin_m
        if span <= 0:
            return None
        ticks = np.arange(-span, span + 1e-9, CANDIDATE_SPACING_M)
        gx, gy = np.meshgrid(ticks, ticks)
        gx, gy = gx.ravel(), gy.ravel()
        distance = np.hypot(gx - here[0], gy - here[1])
        gain = self._unseen_within(gx, gy, GAIN_RADIUS_M) * COVERAGE_CELL_M**2
        worth = (distance >= MIN_STEP_M) & (gain >= MIN_GAIN_M2)
        score = np.where(worth, view_worth(gain, distance), -1.0)
        for fx, fy in self.failed:
            score[np.hypot(gx - fx, gy - fy) <= FAILED_RADIUS_M] = -1
        best, best_score = None, 0.0
        for k in np.argsort(-score):
            if score[k] <= best_score:
                break
            place = (float(gx[k]), float(gy[k]))
            if usable is not None and not usable(*place):
                continue
            if way is None:
                return place
            if plans <= 0:
                return best or place
            plans -= 1
            metres = way(*place)
            if metres is not None and view_worth(gain[k], metres) > best_score:
                best, best_score = place, float(view_worth(gain[k], metres))
        return best

    def gain(self, x: float, y: float) -> float:
        """The ground never looked at round (x, y) [m^2] (as next_view counts it)."""
        unseen = self._unseen_within(np.array([x]), np.array([y]), GAIN_RADIUS_M)
        return float(unseen[0]) * COVERAGE_CELL_M**2

    def _box(self, x: float, y: float, radius: float) -> tuple[int, int, int, int]:
        lo_c = int(math.floor((x - radius + self.half) / COVERAGE_CELL_M))
        hi_c = int(math.floor((x + radius + self.half) / COVERAGE_CELL_M)) + 1
        lo_r = int(math.floor((y - radius + self.half) / COVERAGE_CELL_M))
        hi_r = int(math.floor((y + radius + self.half) / COVERAGE_CELL_M)) + 1
        clip = lambda v: min(max(v, 0), self.n)  # noqa: E731
        return clip(lo_r), clip(hi_r), clip(lo_c), clip(hi_c)

    def _unseen_within(self, xs: np.ndarray, ys: np.ndarray, radius: float) -> np.ndarray:
        """Cells never looked at, inside the site, within the square of half-side
        `radius` of each point (a summed-area table: one lookup per point)."""
        unseen = np.pad((~self.seen).astype(np.int32).cumsum(0).cumsum(1), ((1, 0), (1, 0)))
        k = radius / COVERAGE_CELL_M
        c0 = np.clip(np.floor((xs + self.half) / COVERAGE_CELL_M - k), 0, self.n).astype(int)
        c1 = np.clip(np.floor((xs + self.half) / COVERAGE_CELL_M + k) + 1, 0, self.n).astype(int)
        r0 = np.clip(np.floor((ys + self.half) / COVERAGE_CELL_M - k), 0, self.n).astype(int)
        r1 = np.clip(np.floor((ys + self.half) / COVERAGE_CELL_M + k) + 1, 0, self.n).astype(int)
        return unseen[r1, c1] - unseen[r0, c1] - unseen[r1, c0] + unseen[r0, c0]
