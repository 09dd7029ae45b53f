"""ffc-cad: free-form feature classification (boss / rib / other) on CAD models for FE meshing.

The Python API lives in :mod:`ffc_cad.api` (``classify``, ``train``, ``load_model``); it is imported lazily
here so that ``import ffc_cad`` stays cheap and the kernel-free subpackages
(:mod:`ffc_cad.descriptors`, :mod:`ffc_cad.learning`) never pull in OCP.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__", "classify", "train", "load_model", "default_model_path"]


def __getattr__(name: str):  # PEP 562: lazy API
    if name in ("classify", "train", "load_model", "default_model_path"):
        from ffc_cad import api

        return getattr(api, name)
    raise AttributeError(name)
