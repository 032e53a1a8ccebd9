r"""The contact law (Cundall & Strack 1979; LAMMPS ``gran/hooke/history`` conventions).

* normal force :math:`F_n = k_n\delta - \gamma_n v_n` (linear spring--dashpot; ``v_n`` is the
  rate of separation, so an approaching pair is pushed apart);
* tangential spring with history :math:`F_t = k_t\xi + \gamma_t v_t`, capped at
  :math:`\mu F_n` (Coulomb); when capped, :math:`\xi` is reset so that the capped force is
  reproduced (LAMMPS rescaling); :math:`\xi` is a scalar along the tangent
  :math:`\hat t = (-n_y, n_x)`, which in 2D is the projected history of LAMMPS;
* torque lever arm: the full radius (as ``gran/hooke/history``; ``pair granular`` uses
  :math:`r - \delta/2`);
* walls are contacts with a body of infinite mass at rest.

Helpers take scalars only (inlined into the loops; an array passed per contact would cost its
reference counting).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit_inline
from .containers import ContactLaw, Settings

#: 1 as an unsigned index (``i + ONE`` stays unsigned; ``i + 1`` would be a float)
ONE = np.uint64(1)


@jit_inline
def unsigned_range(lo, hi):
    """``range(lo, hi)`` over unsigned 64-bit indices (``lo``, ``hi`` >= 0).

    numba indexes an array with a signed integer through a branch for negative indices
    (Python's wraparound), which LLVM removes only where it can prove the index >= 0: in a loop
    from a literal 0, not from a runtime ``lo`` (a thread's chunk) nor for a partner read from
    a list. With unsigned indices there is no such branch: a chunk's kick-drift ran 1.5x
    faster per body, the serial pair loop (partners) faster too (docs/dem.md, Performance).
    """
    return range(np.uint64(lo), np.uint64(hi))


@jit_inline
def contact_law(settings: Settings, mu: float) -> ContactLaw:
    """The law of a contact type with friction ``mu`` (grain pairs: μ, walls: μ_wall)."""
    p = settings.physics
    period = p.width if p.periodic else 0.0
    return ContactLaw(p.kn, p.gn, p.kt, p.gt, mu, settings.dt, 1.0 / p.kt, period)


@jit_inline
def nearest_image(dx, period):
    """``dx`` [m] moved by a multiple of ``period`` into [-period/2, period/2) (period > 0);
    ``dx`` itself when period is 0 (no periodic direction)."""
    if period > 0.0:
        return dx - period * math.floor(dx / period + 0.5)
    return dx


@jit_inline
def contact_force(nx, ny, delta, dvx, dvy, wr, xi, law):
    """Linear spring-dashpot + Coulomb-capped tangential spring for one contact.

    ``n`` points from body i to body j, ``dv = v_j - v_i``, ``wr = ω_i r_i + ω_j r_j``.
    Returns the force on i (fx, fy), the signed tangential force ft (torque on i is r_i·ft and
    on j r_j·ft) and the updated history ξ.
    """
    vn = dvx * nx + dvy * ny
    fn = law.kn * delta - law.gn * vn
    vt = -dvx * ny + dvy * nx - wr
    xi = xi + vt * law.dt
    ft = law.kt * xi + law.gt * vt
    cap = law.mu * fn if fn > 0.0 else 0.0
    if abs(ft) > cap:
        ft = cap if ft > 0.0 else -cap
        xi = (ft - law.gt * vt) * law.inv_kt
    fx = -fn * nx - ft * ny
    fy = -fn * ny + ft * nx
    return fx, fy, ft, xi


@jit_inline
def wall_force(nx, ny, delta, vx, vy, wr, xi, law):
    """A body-wall contact (the wall is at rest, infinitely heavy): force, ft, history.

    ``n`` is the wall's outward normal seen from the body, ``delta`` the overlap (no contact
    when <= 0: zero force and a zero history).
    """
    if delta <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    return contact_force(nx, ny, delta, -vx, -vy, wr, xi, law)


@jit_inline
def disk_pair(dx, dy, ri, rj, dvx, dvy, wr, xi, law):
    """Contact of two disks from their separation ``d = x_j - x_i``: (touching, fx, fy, ft,
    new history, overlap); the force (fx, fy) acts on i. One division per contact."""
    rs = ri + rj
    d2 = dx * dx + dy * dy
    if d2 >= rs * rs:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    d = math.sqrt(d2)
    inv_d = 1.0 / d
    nx = dx * inv_d
    ny = dy * inv_d
    delta = rs - d
    fx, fy, ft, xi = contact_force(nx, ny, delta, dvx, dvy, wr, xi, law)
    return True, fx, fy, ft, xi, delta
