r"""Liquefaction models side by side: buoyancy and the OpenQuake engine's models, by name.

The registry :data:`MODELS` maps a name to a model: ``buoyancy`` (the paper's mechanism,
:mod:`seisliq.liquefaction.buoyancy`) and the liquefaction classes of ``openquake.sep.classes``
(:mod:`seisliq.liquefaction.openquake`, computed by OpenQuake's own functions). Every model
follows :class:`LiquefactionModel`:

- ``site_inputs``: the OpenQuake site-model columns it needs; :func:`site_inputs` checks a
  site table (a pandas DataFrame or a mapping of arrays) against them;
- ``intensity``: of PGA [g], PGV [m s-1], magnitude;
- ``probability(sites, pga_g, mag, pgv=None)``: P(liq | IM, site), over sites (S,) or sites x
  ruptures (S, R);
- ``default_shaking_sigma``: ``"median"`` for the models fitted on median shaking,
  ``"integrate"`` for buoyancy; :func:`probability_given_shaking` does either.

Example
-------
>>> import numpy as np
>>> from seisliq.liquefaction import get_model, parse_models
>>> [m.name for m in parse_models("buoyancy,ZhuEtAl2015LiquefactionGeneral")]
['buoyancy', 'ZhuEtAl2015LiquefactionGeneral']
>>> zhu = get_model("ZhuEtAl2015LiquefactionGeneral")
>>> p = zhu.probability({"cti": [4.9, 8.0], "vs30": [425.0, 200.0]}, [0.3, 0.3], 7.0)
>>> bool(p[1] > p[0])
True
"""

from __future__ import annotations

import difflib

from .base import (
    INTENSITIES,
    Column,
    LiquefactionInputError,
    LiquefactionModel,
    SiteInputs,
    site_inputs,
)
from .buoyancy import BuoyancyModel
from .openquake import OPENQUAKE_MODELS, OpenQuakeModel
from .shaking import DEFAULT_SHAKING_NODES, MODES, probability_given_shaking

__all__ = [
    "DEFAULT_MODEL",
    "DEFAULT_SHAKING_NODES",
    "INTENSITIES",
    "MODELS",
    "MODES",
    "BuoyancyModel",
    "Column",
    "LiquefactionInputError",
    "LiquefactionModel",
    "OpenQuakeModel",
    "SiteInputs",
    "available_models",
    "get_model",
    "parse_models",
    "probability_given_shaking",
    "site_inputs",
]

#: The model of ``seisliq map`` and ``seisliq hazard`` when none is named.
DEFAULT_MODEL = "buoyancy"

#: Every model by name (unavailable ones included: see ``model.available``).
MODELS: dict[str, LiquefactionModel] = {"buoyancy": BuoyancyModel(), **OPENQUAKE_MODELS}


def available_models() -> dict[str, str]:
    """Name -> "" for every model that can run here, or the reason it cannot."""
    return {name: m.unavailable_reason for name, m in MODELS.items()}


def get_model(name: str) -> LiquefactionModel:
    """The model called ``name`` (unavailable ones too; their ``probability`` raises the
    reason). An unknown name raises LiquefactionInputError listing the known names."""
    if not isinstance(name, str):
        raise LiquefactionInputError(f"liquefaction model must be a name, got {name!r}")
    try:
        return MODELS[name]
    except KeyError:
        low = name.strip().lower()
        close = [k for k in MODELS if low and low in k.lower()] or difflib.get_close_matches(
            name, MODELS, n=1
        )
        hint = f" (did you mean {close[0]}?)" if close else ""
        raise LiquefactionInputError(
            f"unknown liquefaction model {name!r}{hint}; known: {', '.join(MODELS)}"
        ) from None


def parse_models(text: str, option: str = "--liquefaction-model") -> tuple[LiquefactionModel, ...]:
    """The models of a comma list (``"buoyancy,HazusLiquefaction"``), in order.

    An empty list or item, a repeated name, an unknown name or a model that cannot run here
    (a missing dependency) is refused with one line naming ``option``.
    """
    if not isinstance(text, str) or not text.strip():
        raise LiquefactionInputError(
            f"{option}: give one or more model names separated by commas; known: "
            f"{', '.join(MODELS)}"
        )
    names = [t.strip() for t in text.split(",")]
    if any(not t for t in names):
        raise LiquefactionInputError(f"{option}: empty name in {text!r}")
    seen = set()
    for t in names:
        if t in seen:
            raise LiquefactionInputError(f"{option}: {t} named twice in {text!r}")
        seen.add(t)
    models = []
    for t in names:
        try:
            model = get_model(t)
        except LiquefactionInputError as exc:
            raise LiquefactionInputError(f"{option}: {exc}") from None
        if not model.available:
            raise LiquefactionInputError(f"{option}: {model.unavailable_reason}")
        models.append(model)
    return tuple(models)
