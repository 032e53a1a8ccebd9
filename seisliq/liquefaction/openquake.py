r"""The geospatial and HAZUS liquefaction models of the OpenQuake engine, by name.

Each model is computed by OpenQuake's own function in ``openquake.sep.liquefaction`` (the one
the class of ``openquake.sep.classes`` of the same name calls in ``compute``), with the class's
argument mapping (the site model's ``gwd`` is the functions' ``wtd``/``groundwater_depth``);
nothing is re-implemented here. seisliq's PGV [m s-1] is converted to the functions' cm s-1.

What seisliq takes as P(liq), per model (OpenQuake's outputs in brackets):

==================================  ====================  ==================================
model (OpenQuake class)             function returns      P(liq) is
==================================  ====================  ==================================
HazusLiquefaction                   probability           it (the engine's ``LiqProb``)
ZhuEtAl2015LiquefactionGeneral      (prob, class)         prob (``LiqProb``)
ZhuEtAl2017LiquefactionGeneral      (prob, class, LSE)    prob (``LiqProb``); not LSE [%]
ZhuEtAl2017LiquefactionCoastal      (prob, class, LSE)    prob (``LiqProb``); not LSE [%]
RashidianBaise2020Liquefaction      (prob, class, LSE)    prob (``LiqProb``); not LSE [%]
Bozzoni2021LiquefactionEurope       (prob, class)         prob (``LiqProb``)
AllstadtEtAl2022Liquefaction        (prob, class, LSE)    prob (``LiqProb``); not LSE [%]
TodorovicSilva2022NonParametric     (class, prob)         prob of class 1 (``LiqProb``)
==================================  ====================  ==================================

The binary class (``LiqOccur``: prob above the model's optimal cut) and the liquefaction spatial
extent (LSE, the percentage of a map cell with surface manifestations, Zhu et al. 2017 eq 2)
are not taken. HAZUS's probability includes the map-unit proportion of its susceptibility
category unless ``map_proportion_flag=False`` (the engine's default is True); without it,
P = P(liq | PGA, cat) / (K_M K_w) may exceed 1 (K_M < 1 above Mw 7.6): seisliq caps it at 1
(and only there differs from OpenQuake).

Parameters: ``model.with_params(**kw)`` takes the keyword arguments of the OpenQuake class
(e.g. ``map_proportion_flag`` of HAZUS, ``intercept`` or ``pgv_coeff`` of Zhu et al.) and
passes them to the function. The engine 3.26.2's classes pass ``map_proportion_flag`` only:
its ``compute`` calls the functions with their default coefficients whatever the job gives, so a
non-default coefficient here is not what an engine run with the same ``sec_peril_params`` does.

Breakpoints (for :func:`seisliq.liquefaction.probability_given_shaking`): the intensities where
a model's P(liq | IM) jumps or has a kink, written in OpenQuake's functions (its literals
0.1 g and 3 cm s-1, its MIN_HAZARD clip, the 150 cm s-1 cap of Allstadt et al., the HAZUS
table's ends of the linear part); the quadrature cuts its panels there. They are tested against
the functions (the value or the slope jumps there).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .base import Column, LiquefactionInputError, SiteInputs, intensities, site_inputs

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["OPENQUAKE_MODELS", "OpenQuakeModel"]

CM_PER_M = 100.0
#: HAZUS susceptibility categories (OpenQuake's table keys)
HAZUS_CATEGORIES = ("vh", "h", "m", "l", "vl", "n")

# ------------------------------------------------------------------------------ site columns
VS30 = Column("vs30", "m s-1", "time-averaged shear-wave velocity of the top 30 m", 0.0, True,
              5000.0)  # fmt: skip
GWD = Column("gwd", "m", "groundwater (water-table) depth below ground", 0.0, False, 1000.0)
CTI = Column("cti", "-", "compound topographic index ln(a / tan b)", -10.0, False, 50.0)
DW = Column("dw", "km", "distance to the nearest water body", 0.0, False, 20000.0)
DR = Column("dr", "km", "distance to the nearest river", 0.0, False, 20000.0)
DC = Column("dc", "km", "distance to the nearest coast", 0.0, False, 20000.0)
PRECIP = Column("precip", "mm yr-1", "mean annual precipitation", 0.0, False, 30000.0)
LIQ_SUSC_CAT = Column("liq_susc_cat", "-", "HAZUS liquefaction susceptibility category",
                      categories=HAZUS_CATEGORIES)  # fmt: skip


def _oq():
    """OpenQuake's liquefaction functions (imported on first use)."""
    from openquake.sep.liquefaction import liquefaction

    return liquefaction


# ------------------------------------------------ the classes' compute, argument by argument
# Each adapter is the call of the class's ``compute`` (openquake/sep/classes.py), on arrays whose
# last axis is the sites: pga [g], pgv [cm s-1], mag. It returns OpenQuake's P(liq).
def _hazus(f, s, pga, pgv, mag, kw):
    return f.hazus_liquefaction_probability(
        pga=pga, mag=mag, liq_susc_cat=s["liq_susc_cat"], groundwater_depth=s["gwd"],
        do_map_proportion_correction=kw.get("map_proportion_flag", True),
    )  # fmt: skip


def _zhu2015(f, s, pga, pgv, mag, kw):
    return f.zhu_etal_2015_general(pga=pga, mag=mag, cti=s["cti"], vs30=s["vs30"], **kw)[0]


def _bozzoni2021(f, s, pga, pgv, mag, kw):
    return f.bozzoni_etal_2021_europe(pga=pga, mag=mag, cti=s["cti"], vs30=s["vs30"], **kw)[0]


def _zhu2017_general(f, s, pga, pgv, mag, kw):
    return f.zhu_etal_2017_general(
        pgv=pgv, vs30=s["vs30"], dw=s["dw"], wtd=s["gwd"], precip=s["precip"], **kw
    )[0]


def _zhu2017_coastal(f, s, pga, pgv, mag, kw):
    return f.zhu_etal_2017_coastal(
        pgv=pgv, vs30=s["vs30"], dr=s["dr"], dc=s["dc"], precip=s["precip"], **kw
    )[0]


def _rashidian2020(f, s, pga, pgv, mag, kw):
    return f.rashidian_baise_2020(
        pga=pga, pgv=pgv, vs30=s["vs30"], dw=s["dw"], wtd=s["gwd"], precip=s["precip"], **kw
    )[0]


def _allstadt2022(f, s, pga, pgv, mag, kw):
    return f.allstadt_etal_2022(
        pga=pga, pgv=pgv, mag=mag, vs30=s["vs30"], dw=s["dw"], wtd=s["gwd"],
        precip=s["precip"], **kw,
    )[0]  # fmt: skip


_SESSION = None


def _todorovic_session():
    """The engine's inference session of the trained model shipped in the wheel (as the class's
    ``prepare`` builds it)."""
    global _SESSION
    if _SESSION is None:
        import gzip
        from pathlib import Path

        from openquake.baselib.onnx import PicklableInferenceSession
        from openquake.sep import classes

        path = (
            Path(classes.__file__).parent
            / "liquefaction/data/todorovic_silva_2022/todorovic_silva_2022.onnx.gz"
        )
        with gzip.open(path, "rb") as fh:
            _SESSION = PicklableInferenceSession(fh.read())
    return _SESSION


def _todorovic2022(f, s, pga, pgv, mag, kw):
    # the function stacks its inputs as rows of one matrix: flat arrays of one length
    shape = np.shape(pgv)
    flat = {k: np.broadcast_to(s[k], shape).ravel() for k in ("vs30", "dw", "gwd", "precip")}
    _, prob = f.todorovic_silva_2022_nonparametric_general(
        pgv=np.ravel(pgv), vs30=flat["vs30"], dw=flat["dw"], wtd=flat["gwd"],
        precip=flat["precip"], session=_todorovic_session(),
    )  # fmt: skip
    return np.asarray(prob, dtype=np.float64).reshape(shape)


# -------------------------------------------------------------------------- breakpoints
# The intensities [PGA g, PGV m s-1] where OpenQuake's P(liq | IM) jumps or kinks; each returns
# arrays of shape (S, K).
def _min_hazard(n: int) -> NDArray[np.float64]:
    return np.full((n, 1), _oq().MIN_HAZARD)


def _hazus_breaks(s: SiteInputs, kw) -> dict[str, NDArray]:
    table = _oq().HAZUS_LIQUEFACTION_COND_PROB_PGA_TABLE
    c = np.array([table[k] for k in s["liq_susc_cat"]], dtype=np.float64).reshape(-1, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        lo = np.where(c[:, 0] > 0, c[:, 1] / c[:, 0], np.nan)  # c0 PGA - c1 = 0
        hi = np.where(c[:, 0] > 0, (1.0 + c[:, 1]) / c[:, 0], np.nan)  # ... = 1
    return {"PGA": np.stack([lo, hi], axis=1)}


def _pga_clip_breaks(s: SiteInputs, kw) -> dict[str, NDArray]:
    return {"PGA": _min_hazard(s.n)}


def _zhu2017_breaks(s: SiteInputs, kw) -> dict[str, NDArray]:
    # P = 0 below PGV = 3 cm s-1 (Zhu et al. 2017's heuristic, OpenQuake's literal 3.0; the
    # MIN_HAZARD clip lies below it, where P = 0)
    return {"PGV": np.full((s.n, 1), 3.0 / CM_PER_M)}


def _rashidian_breaks(s: SiteInputs, kw) -> dict[str, NDArray]:
    # and P = 0 below PGA = 0.1 g (Rashidian & Baise 2020, OpenQuake's literal 0.1)
    return {"PGA": np.full((s.n, 1), 0.1), **_zhu2017_breaks(s, kw)}


def _allstadt_breaks(s: SiteInputs, kw) -> dict[str, NDArray]:
    # and PGV capped at 150 cm s-1 (Allstadt et al. 2022, OpenQuake's np.clip(pgv, ..., 150))
    out = _rashidian_breaks(s, kw)
    out["PGV"] = np.concatenate([out["PGV"], np.full((s.n, 1), 150.0 / CM_PER_M)], axis=1)
    return out


def _pgv_clip_breaks(s: SiteInputs, kw) -> dict[str, NDArray]:
    return {"PGV": _min_hazard(s.n) / CM_PER_M}


@dataclass(frozen=True)
class OpenQuakeModel:
    """A liquefaction model of the OpenQuake engine (module docstring), by its class name.

    Attributes: see :class:`seisliq.liquefaction.LiquefactionModel`; ``function`` is the name of
    the function of ``openquake.sep.liquefaction.liquefaction`` that computes it, ``params`` the
    class keyword arguments given by :meth:`with_params`, ``requires`` the Python modules beyond
    the engine that it needs.
    """

    name: str
    function: str
    reference: str
    columns: tuple[Column, ...]
    intensity: tuple[str, ...]
    returns: str
    params: tuple[tuple[str, object], ...] = ()
    requires: tuple[str, ...] = ()
    optional_columns: tuple[Column, ...] = ()
    default_shaking_sigma: Literal["integrate", "median"] = "median"
    _call: Callable = field(default=_zhu2015, repr=False, compare=False)
    _breaks: Callable = field(default=_pga_clip_breaks, repr=False, compare=False)

    @property
    def site_inputs(self) -> tuple[str, ...]:
        """The site-model column names it needs."""
        return tuple(c.name for c in self.columns)

    @property
    def unavailable_reason(self) -> str:
        missing = [m for m in ("openquake.sep", *self.requires) if not _importable(m)]
        if not missing:
            return ""
        return f"{self.name} needs the Python package(s) {', '.join(missing)}, not installed" + (
            f" (pip install {' '.join(missing)})" if "openquake.sep" not in missing else ""
        )

    @property
    def available(self) -> bool:
        return not self.unavailable_reason

    def _check_available(self) -> None:
        reason = self.unavailable_reason
        if reason:
            raise LiquefactionInputError(reason)

    def with_params(self, **params: object) -> OpenQuakeModel:
        """The model with the OpenQuake class's keyword arguments ``params`` (module docstring).

        An unknown name or a non-finite number is refused with the allowed names.
        """
        import inspect

        from openquake.sep import classes

        kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
        signature = inspect.signature(getattr(classes, self.name).__init__)
        allowed = [k for k, p in signature.parameters.items() if k != "self" and p.kind in kinds]
        out = dict(self.params)
        for k, v in params.items():
            if k not in allowed:
                raise LiquefactionInputError(
                    f"{self.name}: unknown parameter {k!r}; allowed: "
                    f"{', '.join(allowed) or 'none'}"
                )
            if k == "map_proportion_flag":
                if not isinstance(v, bool | int | np.bool_) or v not in (0, 1):
                    raise LiquefactionInputError(f"{self.name}: {k} must be True or False")
                v = bool(v)
            elif isinstance(v, bool) or not (isinstance(v, int | float) and math.isfinite(v)):
                raise LiquefactionInputError(f"{self.name}: {k} must be a finite number")
            out[k] = v
        return dataclasses.replace(self, params=tuple(sorted(out.items())))

    def probability(
        self,
        sites: SiteInputs | pd.DataFrame | Mapping[str, ArrayLike],
        pga_g: ArrayLike | None,
        mag: ArrayLike | None = None,
        pgv: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """P(liq | IM, site) by OpenQuake's function.

        Parameters
        ----------
        sites : a site table or :func:`~seisliq.liquefaction.site_inputs` of this model
        pga_g : PGA [g], a number, (S,) or (S, R) (site axis first); NaN: unknown
        mag : moment magnitude, a number, (R,) or the intensity's shape
        pgv : PGV [m s-1], as pga_g (the models of Zhu et al. 2017 and their successors)

        Returns
        -------
        float64 array of the intensity's shape, in [0, 1]; NaN where an intensity is NaN.
        """
        self._check_available()
        s = site_inputs(self, sites)
        pga, m, v, _ = intensities(self, s.n, pga_g, mag, pgv)
        return self.evaluate(s, pga, m, v)

    def evaluate(
        self,
        sites: SiteInputs,
        pga_g: NDArray[np.float64] | None,
        mag: NDArray[np.float64] | None,
        pgv: NDArray[np.float64] | None,
    ) -> NDArray[np.float64]:
        """:meth:`probability` without the checks: arrays of one shape (S,) or (S, M)."""
        arrays = [a for a in (pga_g, pgv, mag) if a is not None]
        shape = np.broadcast_shapes(*(np.shape(a) for a in arrays))

        def sites_last(a):  # OpenQuake's functions take per-site arrays on the last axis
            return None if a is None else np.ascontiguousarray(np.broadcast_to(a, shape).T)

        pgv_cm = None if pgv is None else sites_last(pgv) * CM_PER_M
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            p = self._call(_oq(), sites, sites_last(pga_g), pgv_cm, sites_last(mag),
                           dict(self.params))  # fmt: skip
        p = np.asarray(p, dtype=np.float64)
        p = np.broadcast_to(p, shape[::-1]).T
        return np.minimum(p, 1.0)  # HAZUS without the map proportion may exceed 1

    def breakpoints(self, sites: SiteInputs) -> dict[str, NDArray[np.float64]]:
        """The intensities (PGA [g], PGV [m s-1]) per site, (S, K), where P(liq | IM) jumps or
        has a kink (module docstring); NaN: none for that site."""
        return self._breaks(sites, dict(self.params))


def _importable(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


_ZHU_2017 = (
    "Zhu, J., Baise, L. G., & Thompson, E. M. (2017). An updated geospatial liquefaction model "
    "for global application. Bulletin of the Seismological Society of America, 107(3), "
    "1365-1385. https://doi.org/10.1785/0120160198"
)
_PROB_CLASS = "(prob_liq, out_class): P(liq) is prob_liq"
_PROB_CLASS_LSE = "(prob_liq, out_class, LSE %): P(liq) is prob_liq, LSE not taken"

OPENQUAKE_MODELS: dict[str, OpenQuakeModel] = {
    m.name: m
    for m in (
        OpenQuakeModel(
            "HazusLiquefaction",
            "hazus_liquefaction_probability",
            "FEMA, HAZUS-MH MR5 Earthquake Model Technical Manual, p. 4-21 (no DOI: "
            "https://www.hsdl.org/?view&did=12760, as OpenQuake cites it); its probability "
            "model after Liao, Veneziano & Whitman (1988), J. Geotech. Eng. 114(4), 389-411, "
            "https://doi.org/10.1061/(ASCE)0733-9410(1988)114:4(389)",
            (LIQ_SUSC_CAT, GWD),
            ("PGA", "magnitude"),
            "P(liq | PGA, category) x map-unit proportion / (K_M K_w): P(liq) is it",
            params=(("map_proportion_flag", True),),
            _call=_hazus,
            _breaks=_hazus_breaks,
        ),
        OpenQuakeModel(
            "ZhuEtAl2015LiquefactionGeneral",
            "zhu_etal_2015_general",
            "Zhu, J., Daley, D., Baise, L. G., Thompson, E. M., Wald, D. J., & Knudsen, K. L. "
            "(2015). A geospatial liquefaction model for rapid response and loss estimation. "
            "Earthquake Spectra, 31(3), 1813-1837. https://doi.org/10.1193/121912EQS353M",
            (CTI, VS30),
            ("PGA", "magnitude"),
            _PROB_CLASS,
            _call=_zhu2015,
            _breaks=_pga_clip_breaks,
        ),
        OpenQuakeModel(
            "ZhuEtAl2017LiquefactionGeneral",
            "zhu_etal_2017_general",
            _ZHU_2017 + " (model 2, non-coastal)",
            (VS30, DW, GWD, PRECIP),
            ("PGV",),
            _PROB_CLASS_LSE,
            _call=_zhu2017_general,
            _breaks=_zhu2017_breaks,
        ),
        OpenQuakeModel(
            "ZhuEtAl2017LiquefactionCoastal",
            "zhu_etal_2017_coastal",
            _ZHU_2017 + " (model 1, coastal)",
            (VS30, DR, DC, PRECIP),
            ("PGV",),
            _PROB_CLASS_LSE,
            _call=_zhu2017_coastal,
            _breaks=_zhu2017_breaks,
        ),
        OpenQuakeModel(
            "RashidianBaise2020Liquefaction",
            "rashidian_baise_2020",
            "Rashidian, V., & Baise, L. G. (2020). Regional efficacy of a global geospatial "
            "liquefaction model. Engineering Geology, 272, 105644. "
            "https://doi.org/10.1016/j.enggeo.2020.105644",
            (VS30, DW, GWD, PRECIP),
            ("PGA", "PGV"),
            _PROB_CLASS_LSE,
            _call=_rashidian2020,
            _breaks=_rashidian_breaks,
        ),
        OpenQuakeModel(
            "Bozzoni2021LiquefactionEurope",
            "bozzoni_etal_2021_europe",
            "Bozzoni, F., Boni, R., Conca, D., Lai, C. G., Zuccolo, E., & Meisina, C. (2021). "
            "Megazonation of earthquake-induced soil liquefaction hazard in continental Europe. "
            "Bulletin of Earthquake Engineering, 19(10), 4059-4082. "
            "https://doi.org/10.1007/s10518-020-01008-6",
            (CTI, VS30),
            ("PGA", "magnitude"),
            _PROB_CLASS,
            _call=_bozzoni2021,
            _breaks=_pga_clip_breaks,
        ),
        OpenQuakeModel(
            "AllstadtEtAl2022Liquefaction",
            "allstadt_etal_2022",
            "Allstadt, K. E., Thompson, E. M., Jibson, R. W., Wald, D. J., Hearne, M., Hunter, "
            "E. J., Fee, J., Schovanec, H., Slosky, D., & Haynie, K. L. (2022). The US "
            "Geological Survey ground failure product: near-real-time estimates of "
            "earthquake-triggered landslides and liquefaction. Earthquake Spectra, 38(1), 5-36. "
            "https://doi.org/10.1177/87552930211032685",
            (VS30, DW, GWD, PRECIP),
            ("PGA", "PGV", "magnitude"),
            _PROB_CLASS_LSE,
            _call=_allstadt2022,
            _breaks=_allstadt_breaks,
        ),
        OpenQuakeModel(
            "TodorovicSilva2022NonParametric",
            "todorovic_silva_2022_nonparametric_general",
            "Todorovic, L., & Silva, V. (2022). A liquefaction occurrence model for regional "
            "analysis. Soil Dynamics and Earthquake Engineering, 161, 107430. "
            "https://doi.org/10.1016/j.soildyn.2022.107430",
            (VS30, DW, GWD, PRECIP),
            ("PGV",),
            "(out_class, prob of class 1) of the trained model shipped in the wheel: P(liq) "
            "is the probability of class 1",
            requires=("onnxruntime",),
            _call=_todorovic2022,
            _breaks=_pgv_clip_breaks,
        ),
    )
}
