"""Batch progress on stderr: a rewritten bar with ETA on a terminal, one line per part otherwise."""

from __future__ import annotations

import sys
import time
from typing import TextIO

from ffc_cad.evaluation.progress import ProgressBar

__all__ = ["BatchProgress"]


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class BatchProgress(ProgressBar):
    """``[####------] 12/40 part_0012 ok  0:31 ETA 1:10``; the ETA counts only parts that ran.

    Args:
        total: parts in the batch.
        skipped: parts already done (resumed); they count as done and take no time.
        stream: default ``sys.stderr``.
        enabled: False prints nothing.
    """

    def __init__(self, total: int, skipped: int = 0, stream: TextIO | None = None, enabled: bool = True) -> None:
        self._skipped = skipped
        self._ran = 0
        self._line = False
        stream = stream or sys.stderr
        self._tty = bool(getattr(stream, "isatty", lambda: False)())
        super().__init__(total, "", enabled=enabled and self._tty, stream=stream)
        self._quiet = not enabled
        self.done = skipped

    def part_done(self, name: str, status: str) -> None:
        self._ran += 1
        self.label = f"{name} {status}"
        self.update()
        if not self._tty and not self._quiet:  # a log: one line per part
            self.stream.write(self._text() + "\n")
            self.stream.flush()

    def eta_s(self) -> float | None:
        if self._ran == 0:
            return None
        left = self.total - self.done
        return (time.monotonic() - self._t0) / self._ran * left

    def _text(self) -> str:
        width = 30
        full = int(width * self.done / self.total)
        eta = self.eta_s()
        return (f"[{'#' * full}{'-' * (width - full)}] {self.done}/{self.total} {self.label[:40]:<40} "
                f"{_clock(time.monotonic() - self._t0)} ETA {'?' if eta is None else _clock(eta)}")

    def _draw(self) -> None:
        if self.enabled:
            self.stream.write("\r" + self._text())
            self.stream.flush()
