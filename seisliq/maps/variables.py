"""The variables a scenario map can hold, and the choice of those to compute (issue 23: one
module below :mod:`seisliq.maps.scenario` and :mod:`seisliq.maps.paper_probability`, which both
need it)."""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "EXTRA_VARIABLES",
    "FLOAT_VARIABLES",
    "SCENARIO_VARIABLES",
    "plan_variables",
    "select_variables",
]

FLOAT_VARIABLES = (
    "epicentral_distance",
    "hypocentral_distance",
    "dominant_frequency",
    "energy_density",
    "gamma_implied",
    "gamma_l",
    "threshold_energy_density",
    "magnitude_limit",
    "magnitude_margin",
    "liquefaction_onset_depth",
    "building_sinking",
)
#: The data variables of a scenario map, in order (``liquefiable`` and ``domain_flag`` are
#: bytes).
SCENARIO_VARIABLES = (*FLOAT_VARIABLES, "liquefiable", "domain_flag")


def select_variables(variables: Iterable[str] | str | None) -> tuple[str, ...]:
    """The scenario variables to compute, in :data:`SCENARIO_VARIABLES` order: all for None,
    else the named ones (a name or an iterable of names) and ``domain_flag`` (always kept)."""
    if variables is None:
        return SCENARIO_VARIABLES
    try:
        names = [variables] if isinstance(variables, str) else list(variables)
    except TypeError:
        names = [variables]
    bad = [v for v in names if not isinstance(v, str) or v not in SCENARIO_VARIABLES]
    if bad or not names:
        raise ValueError(
            f"variables out of domain: allowed one or more of {', '.join(SCENARIO_VARIABLES)}; "
            f"got {bad if bad else names!r}"
        )
    chosen = {*names, "domain_flag"}
    return tuple(v for v in SCENARIO_VARIABLES if v in chosen)


#: Variables the paper route adds after its fused chain (not kernel outputs).
EXTRA_VARIABLES = ("p_liquefaction", "land")


def plan_variables(variables, probability: bool, land_mask: bool):
    """(the names asked or None, the chain's variables, the variables added after it)."""
    if variables is None:
        wanted = None
    elif isinstance(variables, str):
        wanted = [variables]
    else:
        try:
            wanted = list(variables)
        except TypeError:
            wanted = [variables]
    if wanted is not None and not wanted:
        select_variables(wanted)  # raises: an empty selection
    extras = [v for v in EXTRA_VARIABLES if wanted is None or v in wanted]
    if wanted is not None:
        if "p_liquefaction" in wanted and not probability:
            raise ValueError("variables: p_liquefaction needs probability=True")
        if "land" in wanted and not land_mask:
            raise ValueError("variables: land needs land_mask=True")
    if not probability and "p_liquefaction" in extras:
        extras.remove("p_liquefaction")
    if not land_mask and "land" in extras:
        extras.remove("land")
    if wanted is None:
        return None, select_variables(None), extras
    names = [v for v in wanted if v not in EXTRA_VARIABLES]
    if "p_liquefaction" in extras:
        names += ["gamma_implied", "gamma_l"]
    return wanted, select_variables(names or ["domain_flag"]), extras
