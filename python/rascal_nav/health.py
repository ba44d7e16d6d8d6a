"""The navigator's watch on its own inputs: which sensor degraded, since when, and
whether it can still drive. Each condition is judged from the streams alone (no truth)
with hysteresis: it is raised once it has held for `on_s` and cleared once it has been
absent for `off_s`, and every raise and clear is kept (`log`, summary.json's
`degraded`).

Conditions that leave the navigator unable to localize or to see the ground stop it
(`holding`): no IMU, no wheels, the pose filter's position uncertain beyond
`LOST_SIGMA_M`, no LIDAR scans, a tilt servo that no longer moves. The others are
reported and the navigator drives on, adapted where it can (a dead encoder's
wheel rebuilt from the other and the gyro; spurious returns filtered from the
sweeps; blind camera frames not classified).
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from dataclasses import dataclass

import numpy as np

#: A fix reporting a horizontal accuracy worse than this is degraded [m] (the paper's
#: receiver: 1-1.5 m).
DEGRADED_FIX_M = 3.0
#: The pose filter's position standard deviation beyond which the rover is lost [m].
LOST_SIGMA_M = 3.0
#: A gyro reading more than this while the wheels stand has a bias beyond what the
#: filter's model expects [rad/s] (the simulated IMU's initial bias is 0.002 per axis).
GYRO_BIAS_RADPS = 0.009
#: Wheel slip (1 - GPS ground speed / wheel speed) raised above / cleared below, over a
#: span of this many seconds.
SLIP_ON, SLIP_OFF = 0.15, 0.08
SLIP_WINDOW_S = 4.0
#: Share of a scan's returns that stand alone (see isolated_returns) above which the
#: LIDAR is seeing spurious returns (clean scans: 0.02% on average, bursts of a few
#: seconds up to 2.5% where the scan plane grazes rough ground; raised after 6 s).
SPURIOUS_SHARE = 0.005
#: The WGS84 equatorial radius: east and north on the datum's tangent plane [m].
EARTH_RADIUS_M = 6_378_137.0
#: A stream is silent once nothing came for this long (a few of its periods) [s].
GAP_S = {"imu": 0.2, "wheels": 0.2, "scan": 0.3, "fix": 1.0}
#: Conditions that stop the navigator.
HOLDING = {"imu.no_data", "wheels.no_data", "localization.lost", "lidar.no_scans",
           "lidar.tilt_stuck"}  # fmt: skip


def isolated_returns(ranges: np.ndarray, base_m: float = 0.2, share: float = 0.03) -> np.ndarray:
    """Returns nearer than both their neighbours in the scan (by more than base_m plus
    `share` of the range): dust and glints stand in front of the surface the rays
    either side of them reach, while a surface spans several rays (a speckle filter, as
    ROS's laser_filters has). Clean simulated scans have 0.02% of these, far away."""
    r = np.asarray(ranges, dtype=float)
    if r.ndim == 1:
        r = r[None, :]
    finite = np.isfinite(r)
    tol = base_m + share * np.where(finite, r, 0.0)
    left = np.full(r.shape, np.inf)  # the neighbour's range less this one's
    right = np.full(r.shape, np.inf)
    with np.errstate(invalid="ignore"):
        left[:, 1:] = r[:, :-1] - r[:, 1:]
        right[:, :-1] = r[:, 1:] - r[:, :-1]
    left = np.nan_to_num(left, nan=np.inf)  # inf - inf: no return beside it either
    right = np.nan_to_num(right, nan=np.inf)
    return finite & (left > tol) & (right > tol)


def despeckle(ranges: np.ndarray) -> np.ndarray:
    """The scans with their isolated returns set to no return (+inf)."""
    out = np.array(ranges, dtype=np.float32, copy=True)
    if out.size:
        out[isolated_returns(out)] = np.inf
    return out


@dataclass
class Condition:
    name: str
    on_s: float
    off_s: float
    active: bool = False
    since: float | None = None  # when the evidence started (or stopped, when active)
    detail: str = ""


class Health:
    """Fed each sensor frame; `active` names what is degraded now."""

    def __init__(self, robot, *, track_m: float, metres_per_tick: float):
        self.robot = robot
        self.track_m = track_m
        self.metres_per_tick = metres_per_tick
        self.conditions = {
            c.name: c
            for c in (
                Condition("gps.no_fix", 2.0, 2.0),
                Condition("gps.degraded_fix", 2.0, 5.0),
                Condition("gps.jumps", 0.5, 3.0),
                Condition("imu.no_data", 0.3, 0.5),
                Condition("imu.gyro_bias", 2.0, 5.0),
                Condition("wheels.no_data", 0.3, 0.5),
                Condition("wheels.slip", 3.0, 5.0),
                Condition("encoders.left_dead", 1.0, 2.0),
                Condition("encoders.right_dead", 1.0, 2.0),
                Condition("lidar.no_scans", 0.7, 0.5),
                Condition("lidar.tilt_stuck", 0.5, 1.0),
                Condition("lidar.spurious", 6.0, 5.0),
                Condition("camera.blind", 0.5, 1.0),
                Condition("localization.lost", 1.0, 3.0),
            )
        }
        self.log: list[dict] = []
        self.last = {"imu": None, "wheels": None, "fix": None, "scan": None}
        self.started = None
        self.tilts = deque()  # (t, tilt) over the last seconds
        self.tilt_seen_moving = False
        self.tilt_hold = None  # (since [s], tilt [rad]) the navigator told the servo to hold
        self.tilt_direction = None
        self.tilt_reversals = deque(maxlen=6)
        self._window, self._window_for = 2.0, None
        self.wheel_window = deque()  # (t, left, right) over the last second
        self.gyro_window = deque()  # (t, gx, gy, gz) over the last two seconds
        self.slip = None  # low-passed 1 - GPS speed / wheel speed
        self.gps_speeds = deque()  # (t, GPS ground speed) over the last seconds
        self.slip_window = deque()  # (t, left, right) over the last SLIP_WINDOW_S
        self.slip_judged_at = -math.inf
        self.fix_offsets = deque(maxlen=5)  # (distance from the filter, accuracy) [m]
        self.wheel_speed = 0.0
        self.spurious = deque()  # (t, share) of sampled scans over the last seconds
        self.scans_seen = 0

    @property
    def active(self) -> list[str]:
        return [c.name for c in self.conditions.values() if c.active]

    @property
    def holding(self) -> list[str]:
        return [n for n in self.active if n in HOLDING]

    def _judge(self, t: float, name: str, evidence: bool, detail: str = "") -> None:
        c = self.conditions[name]
        if evidence:
            c.detail = detail or c.detail
        if evidence != c.active:
            if c.since is None:
                c.since = t
            if t - c.since >= (c.on_s if evidence else c.off_s):
                c.active, c.since = evidence, None
                self.log.append(
                    {"t": round(t, 3), "condition": name, "raised": evidence, "detail": c.detail}
                )
        else:
            c.since = None

    def _silent(self, t: float, name: str, stream: str, gap_s: float) -> None:
        """A stream with nothing newer than gap_s (then on_s more) is raised; one that
        never started is not judged (a robot without that sensor)."""
        seen = self.last[stream]
        if seen is None:
            return
        self._judge(t, name, t - seen > gap_s, f"nothing for {t - seen:.1f} s")

    def feed(self, frame, localizer_sigma_m: float | None, position=None) -> None:
        """One sensor frame; `position`: the pose filter's (x, y) in the world frame now."""
        t = frame.t
        if self.started is None:
            self.started = t
        r = self.robot
        for stream, rows in (("imu", frame.imu), ("wheels", frame.wheels)):
            if len(rows):
                self.last[stream] = float(rows[-1, 0])
        for name, stream in (("imu.no_data", "imu"), ("wheels.no_data", "wheels")):
            if stream == "wheels" and getattr(r, "wheel_odometry", False):
                continue
            self._silent(t, name, stream, GAP_S[stream])
        self._gps(t, frame.gps, position)
        self._gyro(t, frame.imu)
        self._wheels(t, frame)
        self._lidar(t, frame)
        if frame.images:
            image = frame.images[-1][1]
            blind = camera_blind(image)
            self._judge(t, "camera.blind", blind, "saturated frames")
        lost = localizer_sigma_m is not None and localizer_sigma_m > LOST_SIGMA_M
        sigma = localizer_sigma_m or 0.0
        self._judge(t, "localization.lost", lost, f"position sigma {sigma:.1f} m")

    def _gps(self, t: float, gps: np.ndarray, position) -> None:
        if len(gps):
            good = gps[(gps[:, 1] > 0) & np.isfinite(gps[:, 2])]
            if len(good) and position is not None:
                # Fixes far from where the filter holds the rover, for several fixes
                # running, beyond what their accuracy allows: multipath jumps. (East and
                # north on the datum's tangent plane: centimetres off over a site.)
                lat0, lon0 = math.radians(self.robot.datum[0]), self.robot.datum[1]
                north = np.radians(good[:, 2] - self.robot.datum[0]) * EARTH_RADIUS_M
                east = np.radians(good[:, 3] - lon0) * EARTH_RADIUS_M * math.cos(lat0)
                for e, n, h_acc in zip(east, north, good[:, 5], strict=True):
                    self.fix_offsets.append((math.hypot(e - position[0], n - position[1]), h_acc))
                if len(self.fix_offsets) >= 3:
                    off = statistics.median(d for d, _ in self.fix_offsets)
                    acc = statistics.median(a for _, a in self.fix_offsets)
                    what = f"fixes {off:.1f} m from the filter (accuracy {acc:.1f} m)"
                    self._judge(t, "gps.jumps", off > 2.5 * acc, what)
            if len(good):
                self.last["fix"] = float(good[-1, 0])
                h_acc = float(good[-1, 5])
                self._judge(t, "gps.degraded_fix", h_acc > DEGRADED_FIX_M,
                            f"accuracy {h_acc:.1f} m")  # fmt: skip
                for row in good:
                    if math.isfinite(row[7]):
                        self.gps_speeds.append((float(row[0]), float(row[7])))
        while self.gps_speeds and self.gps_speeds[0][0] < t - SLIP_WINDOW_S - 1.0:
            self.gps_speeds.popleft()
        self._silent(t, "gps.no_fix", "fix", GAP_S["fix"])

    def _gyro(self, t: float, imu: np.ndarray) -> None:
        for row in imu:
            self.gyro_window.append((row[0], row[1], row[2], row[3]))
        while self.gyro_window and self.gyro_window[0][0] < t - 2.0:
            self.gyro_window.popleft()

    def _wheels(self, t: float, frame) -> None:
        for row in frame.wheels:
            self.wheel_window.append((row[0], row[1], row[2]))
        while len(self.wheel_window) > 2 and self.wheel_window[0][0] < t - 1.0:
            self.wheel_window.popleft()
        if len(self.wheel_window) < 2:
            return
        (t0, l0, r0), (t1, l1, r1) = self.wheel_window[0], self.wheel_window[-1]
        if t1 - t0 < 0.5:
            return
        k = self.metres_per_tick
        dl, dr = (l1 - l0) * k, (r1 - r0) * k
        self.wheel_speed = (dl + dr) / 2 / (t1 - t0)
        self._slip(t, frame.wheels)
        if dl != 0 and dr != 0:  # both wheels turn: alive, and not standing
            for name in ("encoders.left_dead", "encoders.right_dead"):
                self._judge(t, name, False)
            return
        gyro = [g for g in self.gyro_window if g[0] >= t0]
        if not gyro:
            return
        yaw = float(np.mean([g[3] for g in gyro])) * (t1 - t0)  # turned by the gyro [rad]
        # Standing: the wheels still and the gyro quiet (a stalled wheel or a turn on a
        # dead encoder is not a stand).
        standing = dl == 0 and dr == 0 and max(max(map(abs, g[1:])) for g in gyro) < 0.05
        if standing and len(gyro) > 50:
            rates = np.mean([g[1:] for g in gyro], axis=0)
            bias = float(np.linalg.norm(rates))
            self._judge(t, "imu.gyro_bias", bias > GYRO_BIAS_RADPS,
                        f"{math.degrees(bias):.2f} deg/s while standing")  # fmt: skip
        # One wheel still while the other turns, and the gyro says the rover did not
        # pivot round the still one: that wheel's encoder is dead.
        pivot = yaw * self.track_m  # what the turning wheel would travel, pivoting
        for name, still, moving, sign in (
            ("encoders.left_dead", dl, dr, 1.0), ("encoders.right_dead", dr, dl, -1.0),
        ):  # fmt: skip
            dead = (
                still == 0 and abs(moving) > 0.05 and abs(moving - sign * pivot) > 0.5 * abs(moving)
            )
            alive = still != 0
            if dead or alive:
                self._judge(t, name, dead, "its count stands while the other wheel turns")

    def _slip(self, t: float, wheels: np.ndarray) -> None:
        """Slip from the GPS's ground speed (Doppler: a few cm/s, unlike its position)
        integrated over the last SLIP_WINDOW_S against the wheels' travel over the same
        span, judged once a second while the rover drives forward (backing up, turning
        in place and standing say nothing of it, and the estimate holds)."""
        for row in wheels:
            self.slip_window.append((row[0], row[1], row[2]))
        while len(self.slip_window) > 2 and self.slip_window[0][0] < t - SLIP_WINDOW_S:
            self.slip_window.popleft()
        if t - self.slip_judged_at < 1.0 or len(self.slip_window) < 2:
            return
        (t0, l0, r0), (t1, l1, r1) = self.slip_window[0], self.slip_window[-1]
        k = self.metres_per_tick
        wheel_m = ((l1 - l0) + (r1 - r0)) / 2 * k
        fixes = [(ts, v) for ts, v in self.gps_speeds if t0 <= ts <= t1]
        if t1 - t0 < 0.8 * SLIP_WINDOW_S or wheel_m < 0.3 * SLIP_WINDOW_S or len(fixes) < 5:
            return
        # Only a span the fixes cover throughout (not one across a dropout), and whose
        # counts move as a wheel can (not one across an encoder's return from the dead).
        stamps = [t0] + [ts for ts, _ in fixes] + [t1]
        if max(b - a for a, b in zip(stamps, stamps[1:], strict=False)) > 1.0:
            return
        w = np.array(self.slip_window)
        step = np.abs(np.diff(w[:, 1:3], axis=0)).max() * k
        if step > 3.0 * self.robot.model.max_speed_mps * max(float(np.diff(w[:, 0]).max()), 1e-3):
            return
        self.slip_judged_at = t
        # The fixes' speeds over the span they cover, scaled to the whole span.
        covered = fixes[-1][0] - fixes[0][0]
        gps_m = float(np.mean([v for _, v in fixes])) * (t1 - t0) if covered > 0 else 0.0
        ratio = 1.0 - gps_m / wheel_m
        self.slip = ratio if self.slip is None else self.slip + 0.5 * (ratio - self.slip)
        active = self.conditions["wheels.slip"].active
        evidence = self.slip > (SLIP_OFF if active else SLIP_ON)
        self._judge(t, "wheels.slip", evidence, f"{100 * self.slip:.0f}% slip")

    def _lidar(self, t: float, frame) -> None:
        if len(frame.scan_t):
            self.last["scan"] = float(frame.scan_t[-1])
            for ts, tilt in zip(frame.scan_t, frame.scan_tilt, strict=True):
                if self.tilt_hold is None:  # (a hold's turns are not the sweep's)
                    self._tilt_turns(float(ts), float(tilt))
                self.tilts.append((float(ts), float(tilt)))
            # The share of lone returns, from one scan in twelve (statistics enough).
            self.scans_seen += len(frame.scan_t)
            if self.scans_seen >= 12:
                self.scans_seen = 0
                last = np.asarray(frame.scan_ranges[-1:])
                n, alone = np.isfinite(last).sum(), isolated_returns(last).sum()
                self.spurious.append((float(frame.scan_t[-1]), alone / max(n, 1)))
        self._silent(t, "lidar.no_scans", "scan", GAP_S["scan"])
        window = self._tilt_window()
        while self.tilts and self.tilts[0][0] < t - window:
            self.tilts.popleft()
        while self.spurious and self.spurious[0][0] < t - 2.0:
            self.spurious.popleft()
        if self.tilt_hold is not None and self.tilts:
            # Held, a servo that works is at its tilt within a pass of its sweep (no hold
            # is farther than the whole span); one that does not get there is stuck.
            since, held = self.tilt_hold
            if t - since > self._tilt_window():
                at = math.degrees(self.tilts[-1][1])
                off = abs(self.tilts[-1][1] - held) > math.radians(1.0)
                why = f"the tilt stands at {at:.1f} deg, held at {math.degrees(held):.1f}"
                self._judge(t, "lidar.tilt_stuck", off, why)
        elif len(self.tilts) > 10:
            span = max(x for _, x in self.tilts) - min(x for _, x in self.tilts)
            if span > math.radians(5.0):
                self.tilt_seen_moving = True
            if self.tilt_seen_moving:  # a LIDAR fixed by design never raises it
                at = math.degrees(self.tilts[-1][1])
                self._judge(t, "lidar.tilt_stuck", span < math.radians(1.0),
                            f"the tilt stands at {at:.1f} deg")  # fmt: skip
        if self.spurious:
            share = sum(s for _, s in self.spurious) / len(self.spurious)
            self._judge(t, "lidar.spurious", share > SPURIOUS_SHARE,
                        f"{100 * share:.1f}% of returns stand alone (filtered)")  # fmt: skip

    def hold_tilt(self, t: float, tilt_rad: float | None) -> None:
        """From `t` the servo was told to hold `tilt_rad` (None: to sweep again): a tilt
        that stands where it was told to is not stuck, and the sweep's watch starts
        afresh when it sweeps again."""
        self.tilt_hold = None if tilt_rad is None else (float(t), float(tilt_rad))
        self.tilts.clear()
        self.tilt_direction = None

    def _tilt_turns(self, t: float, tilt: float) -> None:
        """The servo's reversals, for the length of one pass of its sweep."""
        if self.tilts:
            step = tilt - self.tilts[-1][1]
            if step != 0.0:
                direction = math.copysign(1.0, step)
                if self.tilt_direction is not None and direction != self.tilt_direction:
                    self.tilt_reversals.append(t)
                self.tilt_direction = direction

    def _tilt_window(self) -> float:
        """How long a working servo can go without covering a degree: somewhat more
        than one pass of its sweep, as measured (2 s until a pass has been seen)."""
        if len(self.tilt_reversals) < 3:
            return 2.0
        if self._window_for is not self.tilt_reversals[-1]:  # a new reversal: measure again
            turns = list(self.tilt_reversals)
            gaps = [b - a for a, b in zip(turns, turns[1:], strict=False)]
            self._window = max(1.0, 1.3 * statistics.median(gaps))
            self._window_for = self.tilt_reversals[-1]
        return self._window

    def intervals(self) -> list[dict]:
        """Each condition's raised spans: condition, from, to (None: still raised)."""
        out, open_ = [], {}
        for e in self.log:
            if e["raised"]:
                open_[e["condition"]] = e
            elif e["condition"] in open_:
                start = open_.pop(e["condition"])
                out.append({"condition": e["condition"], "from_s": start["t"], "to_s": e["t"],
                            "detail": start["detail"]})  # fmt: skip
        for name, start in open_.items():
            out.append({"condition": name, "from_s": start["t"], "to_s": None,
                        "detail": start["detail"]})  # fmt: skip
        return sorted(out, key=lambda d: d["from_s"])


def camera_blind(image: np.ndarray) -> bool:
    """A frame with nothing to see: saturated (glare) or dark and flat (a covered lens)."""
    small = np.asarray(image)[::8, ::8]
    return bool((small >= 250).mean() > 0.9 or small.std() < 2.0)


class WheelRepair:
    """The encoder ticks as the localizer should see them while Health finds a wheel
    degraded: a dead encoder's count rebuilt from the other wheel and the gyro (the
    turn the gyro measured, over the track, is the difference between the wheels), and
    while the wheels slip, both counts shrunk to the ground speed GPS measures. Clean
    ticks pass through untouched."""

    def __init__(self, track_m: float, metres_per_tick: float):
        self.track_ticks = track_m / metres_per_tick
        self.last = None  # the last real (t, left, right)
        self.out = None  # the last (left, right) handed on, as floats
        self.offset = (0.0, 0.0)  # what the repair has added to the real counts

    def __call__(self, wheels: np.ndarray, imu: np.ndarray, health: Health) -> np.ndarray:
        active = set(health.active)
        dead = [w for w in ("left", "right") if f"encoders.{w}_dead" in active]
        scale = 1.0 - health.slip if "wheels.slip" in active and health.slip else 1.0
        if not len(wheels):
            return wheels
        if not dead and scale == 1.0:
            self.last = tuple(wheels[-1])
            if self.out is None:
                return wheels
            # Healthy again after a repair: the real counts moved by the offset the
            # repair left, with no loop over the rows.
            fixed = np.array(wheels, dtype=float, copy=True)
            fixed[:, 1:3] += self.offset
            fixed[:, 1:3] = np.round(fixed[:, 1:3])
            self.out = (self.last[1] + self.offset[0], self.last[2] + self.offset[1])
            return fixed
        fixed = np.array(wheels, dtype=float, copy=True)
        if self.out is None and self.last is not None:
            self.out = (self.last[1], self.last[2])  # repaired from here on
        for k, (t, left, right) in enumerate(wheels):
            if self.last is None or self.out is None:
                self.last, self.out = (t, left, right), (left, right)
                continue
            t0, l0, r0 = self.last
            dl, dr = left - l0, right - r0
            if dead:
                rows = imu[(imu[:, 0] > t0) & (imu[:, 0] <= t)] if len(imu) else imu
                turned = float(rows[:, 3].mean()) * (t - t0) if len(rows) else 0.0
                if dead == ["left"]:
                    dl = dr - turned * self.track_ticks
                elif dead == ["right"]:
                    dr = dl + turned * self.track_ticks
            self.out = (self.out[0] + scale * dl, self.out[1] + scale * dr)
            self.last = (t, left, right)
            fixed[k, 1:3] = np.round(self.out)
        if self.last is not None and self.out is not None:
            self.offset = (self.out[0] - self.last[1], self.out[1] - self.last[2])
        return fixed
