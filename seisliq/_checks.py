"""Input conversion and the domain-error policy shared by all physics modules.

Policy (see ``seisliq.theory``): physically out-of-domain input raises ``ValueError`` naming the
argument and its allowed range; with ``errors="nan"`` the offending elements become NaN and the
rest are computed. NaN in gives NaN out and never raises: every test below is written so that a
NaN compares False and is therefore never "out of domain".
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .constants import MIN_DENSITY

Errors = Literal["raise", "nan"]
Float = float | NDArray[np.float64]


def _as_number_array(name: str, value: ArrayLike) -> NDArray[np.float64]:
    if value is None:
        raise ValueError(f"{name} is None: give a number or an array of numbers")
    if isinstance(value, str | bytes):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}")
    if isinstance(value, list | tuple) and any(
        v is None or isinstance(v, str | bytes) for v in np.asarray(value, dtype=object).flat
    ):
        raise ValueError(f"{name} holds None or text: give numbers (NaN for a missing value)")
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be a number or an array of numbers, got {type(value).__name__}: {exc}"
        ) from None


def as_float64(**values: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """Each keyword value as a float64 ndarray (0-d for scalars), in the order given.

    float32 and ints are promoted. ``None``, strings and objects that are not numbers raise a
    ``ValueError`` naming the argument (``None`` is not NaN); so do arrays whose shapes do not
    broadcast together (the message names the first argument that does not fit the others).
    """
    arrays = tuple(_as_number_array(name, v) for name, v in values.items())
    if len(arrays) > 1:
        try:
            np.broadcast_shapes(*(a.shape for a in arrays))
        except ValueError:
            shape: tuple[int, ...] = ()
            for name, a in zip(values, arrays, strict=True):
                try:
                    shape = np.broadcast_shapes(shape, a.shape)
                except ValueError:
                    raise ValueError(
                        f"{name} has shape {a.shape}, which does not broadcast with the "
                        f"preceding arguments' shape {shape}"
                    ) from None
    return arrays


def check_errors(errors: str) -> None:
    if errors not in ("raise", "nan"):
        raise ValueError(f"errors must be 'raise' or 'nan', got {errors!r}")


def domain(errors: str, **checks: tuple[NDArray[np.bool_] | bool, str]) -> NDArray[np.bool_]:
    """Combine out-of-domain masks; raise for the first offending argument when errors="raise".

    Each keyword is ``argument=(mask, allowed)``: ``mask`` is True where the argument is out of
    its domain and ``allowed`` is the human-readable allowed range, e.g. ``">= 0"``.
    Returns the union of the masks (a bool array, possibly 0-d).
    """
    check_errors(errors)
    bad: NDArray[np.bool_] = np.asarray(False)
    for name, (mask, allowed) in checks.items():
        mask = np.asarray(mask, dtype=bool)
        if mask.any():
            if errors == "raise":
                raise ValueError(
                    f"{name} out of domain: allowed {allowed} "
                    f"({int(mask.sum())} offending value(s))"
                )
            bad = bad | mask
    return bad


def below(x: NDArray[np.float64], bound: float, *, inclusive: bool = False) -> NDArray[np.bool_]:
    """Mask of ``x < bound`` (``<=`` if inclusive); NaN is never below.

    Large arrays are screened with one NaN-ignoring min-reduction (no temporary) and the mask is
    only built when some element offends, so a clean grid costs one read.
    """
    if x.size > 64:
        low = np.fmin.reduce(x, axis=None)
        if not (low <= bound if inclusive else low < bound):
            return np.zeros((), dtype=bool)
    return x <= bound if inclusive else x < bound


def finish(result: ArrayLike, bad: ArrayLike = False) -> Float:
    """Return ``result`` as float64 with NaN where ``bad``; a 0-d result becomes a Python float."""
    out = np.array(result, dtype=np.float64)  # a fresh array we may write into
    bad = np.asarray(bad, dtype=bool)
    if bad.any():
        out = np.where(bad, np.nan, out)
    if out.ndim == 0:
        return float(out)
    return out


def density_checks(**densities: ArrayLike) -> dict[str, tuple[NDArray[np.bool_], str]]:
    """Domain checks for densities in kg m-3 (positive and not given in g cm-3).

    The pore-fluid density ``rho_w`` may also be exactly 0: a dry medium, whose threshold is the
    paper's dry one (Γ_L = μ); values between 0 and 50 are still refused as g cm-3.
    """
    out = {}
    for name, value in densities.items():
        v = np.asarray(value)
        mask = (v < MIN_DENSITY) | (v == np.inf)
        allowed = f"finite and >= {MIN_DENSITY:g} kg m-3 (give SI, not g cm-3)"
        if name == "rho_w":
            mask = mask & (v != 0)
            allowed = f"0 (dry, no pore fluid) or {allowed}"
        out[name] = (mask, allowed)
    return out


def grain_density_checks(rho_g: ArrayLike, rho_w: ArrayLike) -> dict:
    """:func:`density_checks` of the grain and pore-fluid densities, grains also no lighter
    than the fluid (they would float: no threshold of the paper applies)."""
    checks = density_checks(rho_w=rho_w, rho_g=rho_g)
    checks["rho_g"] = (
        checks["rho_g"][0] | (np.asarray(rho_g) < np.asarray(rho_w)),
        f"{checks['rho_g'][1]} and >= rho_w (grains lighter than the fluid float)",
    )
    return checks


#: Elements per block in :func:`blockwise`: 32768 float64 (256 KiB) keep a kernel's working set
#: in the L2 cache. Kernels write into ``out`` and preallocated scratch buffers (no temporaries:
#: a fresh 256 KiB temporary is mmapped and page-faulted anew on every call).
BLOCK = 32768


class Scratch:
    """Reusable per-call work buffers for :func:`blockwise` kernels."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._buffers: dict[tuple[int, str], np.ndarray] = {}

    def get(self, slot: int, n: int, dtype: type = np.float64) -> np.ndarray:
        """Buffer number ``slot`` of ``dtype``, viewed at length ``n`` (<= size)."""
        key = (slot, np.dtype(dtype).str)
        buf = self._buffers.get(key)
        if buf is None:
            buf = self._buffers[key] = np.empty(self.size, dtype=dtype)
        return buf[:n]


def blockwise(kernel, *arrays: NDArray[np.float64], block: int = BLOCK) -> NDArray[np.float64]:
    """Evaluate an elementwise ``kernel(out, scratch, *chunks)`` block by block (cache blocking).

    Inputs must each be of size 1 or of the broadcast size (a grid and scalars); otherwise they
    are broadcast first. The kernel fills ``out`` (a float64 chunk) and may use
    ``scratch.get(i, len(out), dtype)`` for temporaries. Returns a float64 array of the
    broadcast shape.
    """
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    n = int(np.prod(shape))
    if any(a.size not in (1, n) for a in arrays):
        arrays = tuple(np.broadcast_arrays(*arrays))
    flat = [np.ascontiguousarray(a).reshape(-1) if a.size == n else a.reshape(()) for a in arrays]
    out = np.empty(n, dtype=np.float64)
    scratch = Scratch(min(block, max(n, 1)))
    for start in range(0, n, block):
        sl = slice(start, start + block)
        kernel(out[sl], scratch, *(a[sl] if a.ndim else a for a in flat))
    return out.reshape(shape)


def renamed_keywords(**old_to_new: str):
    """Decorator: keyword arguments renamed in seisliq 0.2 keep working for one release.

    ``@renamed_keywords(dry_layer="water_table_depth")`` accepts ``dry_layer=`` with a
    ``DeprecationWarning`` naming the new keyword (docs/glossary.md lists every rename); giving
    both names is a ``TypeError``. Positional calls are unaffected.
    """
    import functools
    import warnings

    def decorate(func):
        @functools.wraps(func)
        def wrapper(*args, **kwargs):
            for old, new in old_to_new.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(
                            f"{func.__name__}() got both {old!r} (deprecated) and {new!r}"
                        )
                    warnings.warn(
                        f"{func.__name__}(): keyword {old!r} is deprecated and will be removed "
                        f"in seisliq 0.3; use {new!r}",
                        DeprecationWarning,
                        stacklevel=2,
                    )
                    kwargs[new] = kwargs.pop(old)
            return func(*args, **kwargs)

        wrapper.__renamed_keywords__ = dict(old_to_new)
        return wrapper

    return decorate
