"""A small progress bar on stderr (a bar on a terminal, a few lines in a log)."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total: int, label: str, *, enabled: bool = True, stream=None):
        self.total = max(int(total), 1)
        self.label = label
        self.done = 0
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self._last_quarter = -1
        self._last_line = self.t0

    def _eta(self, frac, el) -> str:
        return f", about {el * (1.0 - frac) / frac:.0f} s left" if 0.0 < frac < 1.0 and el > 1.0 else ""

    def update(self, n: int = 1, note: str = "") -> None:
        self.done = min(self.done + n, self.total)
        if not self.enabled:
            return
        frac = self.done / self.total
        now = time.perf_counter()
        el = now - self.t0
        if self.tty:
            bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
            self.stream.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}% {el:6.1f} s{self._eta(frac, el):22s} "
                              f"{note[:40]:40s}")
            if self.done == self.total:
                self.stream.write("\n")
            self.stream.flush()
        else:
            # in a log: a line per quarter, and one at least every 30 s of long work
            q = int(4 * frac)
            if q != self._last_quarter or now - self._last_line >= 30.0:
                self._last_quarter, self._last_line = q, now
                self.stream.write(f"{self.label}: {100 * frac:.0f}% ({self.done}/{self.total}, {el:.1f} s"
                                  f"{self._eta(frac, el)}) {note}\n")
                self.stream.flush()
