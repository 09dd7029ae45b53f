"""Which parameters ``ffc evaluate`` tests: the shipped recipe, the paper's, or either with overrides."""

from __future__ import annotations

from typing import Any

from ffc_cad.errors import InputError
from ffc_cad.params import Params

__all__ = ["PAPER_RECIPE", "paper_params", "evaluation_params"]

#: the paper's method (section 3.5, Table 1): [BoF | TH] with equal weights, the k-NN vote with K_N 3,
#: no shape or casting block
PAPER_RECIPE: dict[str, Any] = {"k_neighbors": 3, "bof_weight": 1.0, "th_weight": 1.0, "shape_weight": 0.0,
                                "casting_weight": 0.0, "classifier": "knn"}


def paper_params(base: Params) -> Params:
    """``base`` (its descriptors and codebook settings) with the paper's classifier recipe."""
    return Params.from_dict({**base.to_dict(), **PAPER_RECIPE})


def evaluation_params(base: Params, overrides: dict[str, Any], paper: bool) -> Params:
    """The parameters under test.

    Args:
        base: the shipped recipe (the bundled model's parameters) or a model's own.
        overrides: Params fields given on the command line (``-k``, ``--th-weight`` ...).
        paper: apply :data:`PAPER_RECIPE` (then no recipe field may be overridden: it would not be the paper's).

    Returns:
        The validated parameters.

    Raises:
        InputError: ``paper`` together with an override of a recipe field.
        ParamsError: an override out of range.
    """
    if paper:
        clash = sorted(set(overrides) & set(PAPER_RECIPE))
        if clash:
            raise InputError(f"--paper fixes {', '.join(clash)}: drop the option(s) or drop --paper")
        base = paper_params(base)
    return Params.from_dict({**base.to_dict(), **overrides})
