"""Atomic output: write to a temporary file beside the target, then rename over it.

A failure at any point leaves no half-written output, and the target appears whole or not at all.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator

from ffc_cad.errors import OutputError

__all__ = ["atomic_output", "atomic_write_text", "atomic_write_bytes", "check_writable", "prepare_output_dir"]


def check_writable(path: Path) -> None:
    """Fail early, before any work, when ``path`` cannot be created.

    Raises:
        OutputError: the folder is missing or not writable, or ``path`` is a folder.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError("output path is a folder", path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError("output folder does not exist", path)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError("output folder is not writable", path)
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError("output file is not writable", path)
    # access() says yes to root and knows nothing of /proc or read-only mounts: try a file there
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=parent)
    except OSError as exc:
        raise OutputError(f"cannot write in the output folder ({exc.strerror or exc.__class__.__name__})", path) from None
    os.close(fd)
    os.unlink(probe)


def prepare_output_dir(out_dir: str | os.PathLike[str]) -> Path:
    """Create an output folder (and its parents) when missing.

    Raises:
        OutputError: the path is a file, cannot be created or is not writable.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise OutputError("output path exists and is not a folder", out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create output folder ({exc.strerror or exc.__class__.__name__})", out) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise OutputError("output folder is not writable", out)
    return out


@contextlib.contextmanager
def atomic_output(path: Path, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it to ``path``, else delete it."""
    path = Path(path)
    check_writable(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or path.suffix, dir=path.parent or ".")
    except OSError as exc:
        raise OutputError(f"cannot write in the output folder ({exc.strerror or exc.__class__.__name__})", path) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o644)
        try:
            os.replace(tmp_path, path)
        except OSError as exc:
            raise OutputError(f"cannot write the output file ({exc.strerror or exc.__class__.__name__})", path) from None
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def atomic_write_bytes(path: Path, data: bytes) -> None:
    with atomic_output(path) as tmp:
        tmp.write_bytes(data)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))
