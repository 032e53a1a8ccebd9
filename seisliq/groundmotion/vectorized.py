r"""Vectorized equals of hazardlib helpers that loop in Python over the rupture-site pairs.

hazardlib 3.26's Parker et al. (2020) subduction models compute their within-event σ with a
Python ``for`` loop over every pair (``openquake.hazardlib.gsim.parker_2020.get_stddevs``); on
the hazard integral's 2.3 million pairs of the default run it took 5–13 s, more than every
other model together. :func:`parker2020_stddevs` is the same relation in NumPy, and
:func:`vectorized_gmm_helpers` puts it in hazardlib's place while seisliq calls the models
(reference-counted under a lock, so threads of one process may nest it; the original comes
back when the last caller leaves). The values are hazardlib's to round-off (a test compares
them on random pairs, relative 1e-12).

Parker, G. A., Stewart, J. P., Boore, D. M., Atkinson, G. M., Hassani, B. (2020). NGA-Subduction
global ground-motion models with regional adjustment factors. PEER Report 2020/03, ch. 5:

.. math:: \phi^2(R, V_{S30}) = \phi_{21} + (\phi_{22} - \phi_{21})
          \frac{\ln(R/R_1)}{\ln(R_2/R_1)}\Big|_{R_1}^{R_2}
          + \phi_{2V}\, \frac{\ln(V_2/\min(V_2, V_{S30}))}{\ln(V_2/V_1)}\Big|^{1}
          \frac{\ln(R_2/\mathrm{clip}(R, R_1, R_2))}{\ln(R_2/R_1)}

with R₁ = 200 km, R₂ = 500 km, V₁ = 200 m/s, V₂ = 500 m/s; σ = sqrt(τ² + φ²).
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["parker2020_stddevs", "vectorized_gmm_helpers"]

_R1, _R2 = 200.0, 500.0  # km
_V1, _V2 = 200.0, 500.0  # m/s


def parker2020_stddevs(C, rrup: ArrayLike, vs30: ArrayLike) -> list:
    """Total σ, τ and φ of Parker et al. (2020) (module docstring), vectorized.

    ``C`` is the model's coefficient row for one IMT (keys ``phi21``, ``phi22``, ``phi2V``,
    ``Tau``); ``rrup`` [km] and ``vs30`` [m/s] broadcast. Returns ``[sigma, tau, phi]`` as
    hazardlib's ``get_stddevs`` does.
    """
    rrup = np.asarray(rrup, dtype=float)
    vs30 = np.asarray(vs30, dtype=float)
    phi21, phi22, phi2v = C["phi21"], C["phi22"], C["phi2V"]
    ramp = (phi22 - phi21) / (np.log(_R2) - np.log(_R1))
    with np.errstate(divide="ignore", invalid="ignore"):
        mid = ramp * (np.log(rrup) - np.log(_R1)) + phi21
    phi_rv = np.where(rrup <= _R1, phi21, np.where(rrup >= _R2, phi22, mid))
    r_term = np.log(_R2 / np.maximum(_R1, np.minimum(_R2, rrup))) / np.log(_R2 / _R1)
    v_term = np.where(vs30 <= _V1, 1.0, np.log(_V2 / np.minimum(_V2, vs30)) / np.log(_V2 / _V1))
    phi_rv = phi_rv + np.where(vs30 < _V2, phi2v * v_term * r_term, 0.0)
    phi_tot = np.sqrt(phi_rv)
    return [np.sqrt(C["Tau"] ** 2 + phi_tot**2), C["Tau"], phi_tot]


_LOCK = threading.Lock()
_USERS = 0
_SAVED: dict = {}


def _targets() -> dict:
    # hazardlib: an optional heavy dependency, imported when used
    from openquake.hazardlib.gsim import parker_2020

    return {(parker_2020, "get_stddevs"): parker2020_stddevs}


@contextlib.contextmanager
def vectorized_gmm_helpers() -> Iterator[None]:
    """While inside, hazardlib's Python-loop helpers are replaced by their vectorized equals
    (module docstring); nesting and threads are safe."""
    global _USERS
    with _LOCK:
        if _USERS == 0:
            for (module, name), fast in _targets().items():
                _SAVED[(module, name)] = getattr(module, name)
                setattr(module, name, fast)
        _USERS += 1
    try:
        yield
    finally:
        with _LOCK:
            _USERS -= 1
            if _USERS == 0:
                for (module, name), original in _SAVED.items():
                    setattr(module, name, original)
                _SAVED.clear()
