"""u-blox UBX and NMEA receiver logs -> GPS fixes in the layout the filters take
(rascal_nav.recording.PVT_FIELDS: t, status, lat, lon, alt, h_acc, v_acc, speed, course,
num_sats; status 0 no fix, 2 2D, 3 3D).

UBX: NAV-PVT, and NAV-PVAT from sensor-fusion receivers (parsed by pyubx2). NMEA: GGA
(position, quality, satellites), RMC (speed, course, date; its position when there is no
GGA), GST (accuracy) and GLL, from any talker (GP, GN, IN, ...; parsed by pynmeagps
through pyubx2). Streams may mix UBX, NMEA and RTCM3 (RTCM is skipped as not a fix).

A message that fails its checksum or ends early is skipped; the reader resynchronises on
the next frame header and keeps every good message. `GnssLog.errors` counts the
skipped ones by reason and keeps the first few messages verbatim, so that a report can
say what was wrong and where.
"""

from __future__ import annotations

import datetime as dt
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rascal_nav.errors import BadFile

#: Horizontal accuracy from HDOP when a log has no GST or hAcc: a user equivalent range
#: error of a standalone receiver [m].
UERE_M = 1.5
ERROR_EXAMPLES = 5
EPOCH = dt.datetime(1970, 1, 1, tzinfo=dt.UTC)


@dataclass
class GnssLog:
    path: Path
    fixes: np.ndarray  # (N, 10) in PVT_FIELDS order
    messages: Counter = field(default_factory=Counter)  # good messages by identity
    errors: Counter = field(default_factory=Counter)  # skipped messages by reason
    error_examples: list[str] = field(default_factory=list)

    def report(self) -> str:
        good = sum(self.messages.values())
        text = f"{self.path.name}: {good} good messages, {len(self.fixes)} fixes"
        if self.errors:
            why = ", ".join(f"{n} {reason}" for reason, n in self.errors.most_common())
            text += f"; skipped {sum(self.errors.values())} ({why})"
        return text


def _reason(message: str) -> str:
    m = message.lower()
    if "checksum" in m or "crc" in m:
        return "bad checksum"
    if "terminated" in m or "truncated" in m or "incomplete" in m:
        return "truncated"
    return "unparseable"


def _seconds(date: dt.date, time: dt.time) -> float:
    stamp = dt.datetime.combine(date, time, tzinfo=dt.UTC)
    return (stamp - EPOCH).total_seconds()


def _ubx_fix(p) -> tuple:
    second = getattr(p, "second", getattr(p, "sec", 0))
    t = _seconds(dt.date(p.year, p.month, p.day), dt.time(p.hour, p.min, 0)) + second
    t += p.nano * 1e-9
    ok = getattr(p, "gnssFixOk", getattr(p, "gnssFixOK", 0))
    status = {2: 2, 3: 3, 4: 3}.get(p.fixType, 0) if ok else 0
    course = getattr(p, "headMot", getattr(p, "motHeading", math.nan))
    return (
        t,
        status,
        p.lat,
        p.lon,
        p.height * 1e-3,
        p.hAcc * 1e-3,
        p.vAcc * 1e-3,
        p.gSpeed * 1e-3,
        course,
        p.numSV,
    )


class _NmeaEpochs:
    """NMEA sentences of one epoch (same time of day) merged into a fix."""

    def __init__(self) -> None:
        # Unknown until the first RMC: sentences before it (a GGA leads each epoch) are
        # dated by it when it comes, not by 1970.
        self.date = None
        self.rows: dict[tuple, dict] = {}

    def add(self, p) -> None:
        kind = p.msgID
        time = getattr(p, "time", None)
        if kind == "RMC" and getattr(p, "date", None):
            if self.date is None:
                self.rows = {(p.date if d is None else d, t): r for (d, t), r in self.rows.items()}
            self.date = p.date
        if not isinstance(time, dt.time):
            return
        row = self.rows.setdefault((self.date, time), {})
        if kind == "GGA":
            row.update(lat=p.lat, lon=p.lon, alt=_number(p.alt), sats=_number(p.numSV))
            row["status"] = 0 if int(_number(p.quality) or 0) == 0 else 3
            row["hdop"] = _number(p.HDOP)
        elif kind == "RMC":
            row.setdefault("lat", p.lat)
            row.setdefault("lon", p.lon)
            row.setdefault("status", 3 if p.status == "A" else 0)
            knots, course = _number(p.spd), _number(p.cog)
            row["speed"] = knots * 0.514444 if knots is not None else math.nan
            row["course"] = course if course is not None else math.nan
        elif kind == "GLL":
            row.setdefault("lat", p.lat)
            row.setdefault("lon", p.lon)
            row.setdefault("status", 3 if p.status == "A" else 0)
        elif kind == "GST":
            lat_s, lon_s = _number(p.stdLat), _number(p.stdLong)
            if lat_s is not None and lon_s is not None:
                row["h_acc"] = math.hypot(lat_s, lon_s) / math.sqrt(2)
            row["v_acc"] = _number(p.stdAlt)

    def fixes(self) -> list[tuple]:
        out = []
        # A log with no RMC at all has times of day only (dated 1970-01-01).
        dated = {_seconds(d or EPOCH.date(), time): r for (d, time), r in self.rows.items()}
        for t, r in sorted(dated.items()):
            if _number(r.get("lat")) is None or _number(r.get("lon")) is None:
                continue
            h_acc = r.get("h_acc")
            if h_acc is None:
                h_acc = UERE_M * r["hdop"] if r.get("hdop") else math.nan
            v_acc = r.get("v_acc")
            out.append(
                (
                    t,
                    r.get("status", 3),
                    float(r["lat"]),
                    float(r["lon"]),
                    r.get("alt") if r.get("alt") is not None else math.nan,
                    h_acc,
                    v_acc if v_acc is not None else math.nan,
                    r.get("speed", math.nan),
                    r.get("course", math.nan),
                    r.get("sats") or 0,
                )
            )
        return out


def _number(value) -> float | None:
    if value in (None, ""):
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def read_gnss_log(path: str | Path) -> GnssLog:
    """Reads a UBX, NMEA or mixed receiver log (see the module doc)."""
    import pyubx2

    path = Path(path)
    if not path.exists():
        raise BadFile(f"{path}: no such file")
    log = GnssLog(path=path, fixes=np.zeros((0, 10)))
    ubx_fixes: list[tuple] = []
    nmea = _NmeaEpochs()

    def on_error(error: Exception) -> None:
        text = str(error)
        log.errors[_reason(text)] += 1
        if len(log.error_examples) < ERROR_EXAMPLES:
            log.error_examples.append(text)

    with path.open("rb") as stream:
        reader = pyubx2.UBXReader(
            stream,
            protfilter=pyubx2.UBX_PROTOCOL | pyubx2.NMEA_PROTOCOL | pyubx2.RTCM3_PROTOCOL,
            quitonerror=pyubx2.ERR_LOG,
            errorhandler=on_error,
        )
        stuck_at = None
        while True:
            try:
                raw, parsed = reader.read()
            except Exception as e:  # noqa: BLE001 - the parser's own failure on bad bytes
                # (a flipped byte gave UnicodeDecodeError): that message is skipped and
                # counted, the read goes on from past it.
                if stream.tell() == stuck_at:
                    break
                stuck_at = stream.tell()
                on_error(ValueError(f"undecodable message: {type(e).__name__}: {e}"))
                continue
            if raw is None:
                break
            if parsed is None:
                continue
            identity = str(getattr(parsed, "identity", type(parsed).__name__))
            try:
                if identity in ("NAV-PVT", "NAV-PVAT"):
                    ubx_fixes.append(_ubx_fix(parsed))
                elif hasattr(parsed, "msgID") and hasattr(parsed, "talker"):
                    nmea.add(parsed)
            except (AttributeError, TypeError, ValueError) as e:
                on_error(ValueError(f"{identity}: {e}"))
                continue
            log.messages[identity] += 1
    rows = ubx_fixes if ubx_fixes else nmea.fixes()
    if sum(log.messages.values()) == 0:
        raise BadFile(f"{path}: no UBX or NMEA message found ({log.report()})")
    log.fixes = np.array(rows, float).reshape(-1, 10)
    return log


def smooth_fixes(fixes: np.ndarray):
    """A receiver's good fixes (PVT_FIELDS rows) smoothed by the pose filter with the
    receiver's own velocity (speed, course rate) as its motion model; ENU about the first
    fix. Returns the filter's output, the fixes in ENU (N, 3) and the datum."""
    from rascal_nav import _core
    from rascal_nav.geodesy import enu_from_geodetic

    fixes = fixes[np.argsort(fixes[:, 0], kind="stable")]
    datum = tuple(float(v) for v in fixes[0, 2:5])
    enu = enu_from_geodetic(fixes[:, 2], fixes[:, 3], fixes[:, 4], *datum)
    heading = np.unwrap(np.pi / 2 - np.radians(fixes[:, 8]))
    moving = fixes[:, 7] > 0.5
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(moving, np.gradient(heading, fixes[:, 0]), 0.0)
    rate = np.where(np.isfinite(rate), rate, 0.0)
    twist = np.column_stack([fixes[:, 0], fixes[:, 7], rate])
    gps = np.column_stack([fixes[:, 0], enu[:, :2], fixes[:, 5]])
    none = np.zeros((0, 2))
    out = _core.localize_odometry(twist, none, none, gps, 0.1, {"gps_noise_scale": 1.0})
    return out, enu, datum
