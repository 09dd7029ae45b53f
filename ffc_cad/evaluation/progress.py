"""A minimal progress bar on stderr, silent when stderr is not a terminal."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """``[#####-----] 12/40 label  0:31`` on one rewritten stderr line.

    Args:
        total: number of steps.
        label: text after the counter.
        enabled: ``None`` = only when the stream is a terminal.
        stream: default ``sys.stderr``.
    """

    def __init__(self, total: int, label: str = "", enabled: bool | None = None, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.enabled = bool(isatty()) if enabled is None else bool(enabled)
        self.total, self.label, self.done = max(int(total), 1), label, 0
        self._t0 = time.monotonic()
        self._draw()

    def set_label(self, label: str) -> None:
        self.label = label
        self._draw()

    def update(self, n: int = 1) -> None:
        self.done = min(self.done + n, self.total)
        self._draw()

    def __call__(self, *args: object, **kwargs: object) -> None:
        """Callable form, usable as a ``tick`` / ``progress`` callback (arguments ignored)."""
        self.update()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
        self.enabled = False

    def _draw(self) -> None:
        if not self.enabled:
            return
        width = 30
        full = int(width * self.done / self.total)
        el = int(time.monotonic() - self._t0)
        self.stream.write(f"\r[{'#' * full}{'-' * (width - full)}] {self.done}/{self.total} {self.label[:40]:<40} "
                          f"{el // 60}:{el % 60:02d}")
        self.stream.flush()

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
