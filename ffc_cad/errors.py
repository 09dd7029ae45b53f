"""Errors that the front ends turn into one-line messages and distinct exit codes.

Every error raised on bad input is an :class:`FFCError` whose message names the file and the problem,
so the CLI can print ``error: <message>`` and exit without a traceback.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["ExitCode", "FFCError", "InputError", "ModelError", "OutputError"]


class ExitCode(IntEnum):
    """Process exit codes of the ``ffc`` command (cq-cli style: distinct, documented)."""

    OK = 0
    INTERNAL = 1  #: an unexpected failure (a bug): the only case that prints a traceback
    BAD_INPUT = 2  #: bad input file, feature map, model file, arguments or output path
    SOME_FEATURES_FAILED = 3  #: outputs written, but some features could not be meshed or described (ffc batch: some parts failed)
    RULE_NOT_MET = 4  #: ``ffc mesh --check``: the mesh is written, but a meshing rule is violated
    INTERRUPTED = 130


class FFCError(Exception):
    """Base of all expected failures. ``str(err)`` is the whole one-line message."""

    exit_code: ExitCode = ExitCode.BAD_INPUT

    def __init__(self, message: str, path: object | None = None) -> None:
        self.path = None if path is None else str(path)
        text = " ".join(str(message).split())  # one line, always
        super().__init__(f"{self.path}: {text}" if self.path else text)


class InputError(FFCError):
    """A part, mesh, feature map or dataset that cannot be used."""


class ModelError(FFCError):
    """A model file that is unreadable, damaged, of another schema version or of a foreign format."""


class OutputError(FFCError):
    """An output path that cannot be written."""
