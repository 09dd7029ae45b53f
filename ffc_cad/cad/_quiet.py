"""Keep OCCT's console chatter (transfer statistics) off the process's stdout.

OCCT's default messenger writes to C++ ``std::cout``, i.e. straight to file descriptor 1, so
``contextlib.redirect_stdout`` cannot catch it: the descriptor itself is pointed at ``/dev/null``.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import threading
from typing import Iterator

__all__ = ["quiet_stdout"]

_LOCK = threading.RLock()  # fd 1 is process-global: one redirect at a time
_LIBC = ctypes.CDLL(None)


def _flush_all() -> None:
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    _LIBC.fflush(None)  # C stdio buffers (std::cout is synced with them by default)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Send everything written to fd 1 inside the block to ``/dev/null``; stderr is untouched.

    Re-entrant. While the block runs, prints from other threads are discarded too.
    """
    with _LOCK:
        _flush_all()
        saved = os.dup(1)
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, 1)
            yield
        finally:
            _flush_all()
            os.dup2(saved, 1)
            os.close(saved)
            os.close(devnull)
