"""Progress on stderr for long work: a live line on a terminal, a line per 10% elsewhere."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, label: str, total: int, *, enabled: bool = True, stream=None):
        self.label, self.total, self.enabled = label, max(int(total), 1), enabled
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self._last_shown = -1.0
        self._last_decile = -1

    def __call__(self, done: int, total: int | None = None) -> None:
        if not self.enabled:
            return
        total = total or self.total
        fraction = done / max(total, 1)
        elapsed = time.perf_counter() - self.start
        line = f"{self.label}: {fraction:6.1%} ({done}/{total}) {elapsed:6.1f} s"
        if self.tty:
            now = time.perf_counter()
            if now - self._last_shown > 0.1 or done >= total:
                self.stream.write("\r" + line)
                if done >= total:
                    self.stream.write("\n")
                self.stream.flush()
                self._last_shown = now
        else:
            decile = int(fraction * 10)
            if decile != self._last_decile:
                self._last_decile = decile
                self.stream.write(line + "\n")
                self.stream.flush()


class CampaignProgress:
    """A campaign's progress on stderr: on a terminal, a live bar (done of total,
    missions per minute, time to go, failures); elsewhere one `k/N` line per finished
    mission, with what it did."""

    def __init__(self, total: int, *, already: int = 0, enabled: bool = True, stream=None):
        self.total, self.done, self.enabled = total, already, enabled
        self.ran = self.failures = 0
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self._drawn = False

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        rate = 60.0 * self.ran / elapsed if elapsed > 0 and self.ran else 0.0
        left = self.total - self.done
        eta = f"{_clock(60.0 * left / rate)}" if rate > 0 else "-"
        width = 24
        filled = int(width * self.done / max(self.total, 1))
        bar = "#" * filled + "-" * (width - filled)
        return (
            f"[{bar}] {self.done}/{self.total} {rate:5.1f}/min ETA {eta} failures {self.failures}"
        )

    def finished(self, mission, record: dict) -> None:
        self.done += 1
        self.ran += 1
        failed = record.get("status") != "done"
        self.failures += failed
        if not self.enabled:
            return
        if self.tty:
            if failed:  # a failure gets its own line above the bar
                self.stream.write(f"\r\x1b[K{mission.label}: failed: {record.get('error')}\n")
            self.stream.write("\r\x1b[K" + self.line())
            self._drawn = True
        else:
            elapsed = time.perf_counter() - self.start
            if failed:
                what = f"failed: {record.get('error')}"
            else:
                a = record["audit"]
                what = (
                    f"{record['rocks_collected']} rocks, goals {a['goals_reached']}/"
                    f"{a['goals_reachable']}, contacts {a['contacts']}, own-lethal "
                    f"{record['moves_into_own_lethal_cells']}, {record['wall_clock_s']:.1f} s"
                )
            self.stream.write(
                f"{self.done}/{self.total} [{elapsed:5.0f} s] {mission.label}: {what}\n"
            )
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty and self._drawn:
            self.stream.write("\n")
            self.stream.flush()


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"
