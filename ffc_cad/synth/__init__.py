"""Synthetic labelled parts for training: cast/forged-looking bases carrying bosses, ribs and others.

Entry point: :func:`generate_dataset` (``ffc synth`` calls it). Every face of a written part belongs to
at most one feature; labels come from construction and are mapped to the FaceN names of the STEP file
as re-read by :func:`ffc_cad.cad.reader.load_part`.
"""

from ffc_cad.extras import Extra, require

require("build123d", Extra.SYNTH, "ffc synth")  # before the modules that import it

from ffc_cad.synth.dataset import DatasetSummary, PartRecord, Preset, generate_dataset, make_part, plan_parts
from ffc_cad.synth.types import Family, FeatureKind, Label

__all__ = ["generate_dataset", "DatasetSummary", "PartRecord", "Preset", "Family", "FeatureKind", "Label",
           "make_part", "plan_parts"]
