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
