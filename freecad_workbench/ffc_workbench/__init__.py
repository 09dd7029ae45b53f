"""FFC workbench for FreeCAD: classify free-form features (boss / rib / other) with the ``ffc`` CLI.

The project's pipeline never runs inside FreeCAD: the workbench exports the object's shape as BREP,
writes an ``ffc-features/1`` map, calls ``ffc`` in its own process and reads back the ``ffc-report/1``.

Modules without a GUI import (usable from ``freecadcmd``): :mod:`.labels`, :mod:`.selection`,
:mod:`.runner`, :mod:`.pipeline`, :mod:`.export`, :mod:`.prefs`.
GUI only: :mod:`.commands`, :mod:`.legend`, :mod:`.messages` (falls back to the console).
"""

__version__ = "0.1.0"
