r"""The DEM engine: owns the state, picks dt, runs the kernels, guards against blow-ups.

Contact-time formulas of the linear spring--dashpot (used for dt and by the tests):

.. math::
    \omega_0 = \sqrt{k_n/m_{eff}},\quad \zeta = \frac{\gamma_n}{2\sqrt{k_n m_{eff}}},\quad
    t_c = \frac{\pi}{\omega_0\sqrt{1-\zeta^2}},\quad
    e_n = \exp\!\left(-\frac{\pi\zeta}{\sqrt{1-\zeta^2}}\right)

(e.g. Schäfer, Dippel & Wolf 1996, J. Phys. I France 6, 5). The time step is
``dt = dt_fraction × π sqrt(m_eff,min / k_n)``: the *undamped* contact time of the lightest
pair, which is shorter than the damped one, so the safety factor holds for any damping.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import kernels as K

__all__ = [
    "DEMGuardError",
    "Engine",
    "Physics",
    "contact_time",
    "restitution",
]


#: beds with more grains than this are reordered along a Morton curve (``Engine(sort=None)``)
SORT_MIN_GRAINS = 4096

#: the kinetic-energy guard fires above this multiple of the energy scale of the scene
KE_GUARD_FACTOR = 10.0


class DEMGuardError(RuntimeError):
    """A run was stopped because overlaps or the kinetic energy left their safe range."""


def _damping_ratio(m_eff, kn, gn):
    m_eff, kn, gn = (np.asarray(v, dtype=np.float64) for v in (m_eff, kn, gn))
    return gn / (2.0 * np.sqrt(kn * m_eff))


def contact_time(m_eff: ArrayLike, kn: ArrayLike, gn: ArrayLike = 0.0) -> float | NDArray:
    r"""Duration [s] of a linear spring--dashpot contact, :math:`\pi/(\omega_0\sqrt{1-\zeta^2})`.

    Parameters
    ----------
    m_eff : array_like  effective mass m_i m_j/(m_i+m_j) (m_i for a wall) [kg], > 0
    kn : array_like     normal stiffness [N m-1], > 0
    gn : array_like     normal dashpot [N s m-1], >= 0; NaN where overdamped (ζ >= 1)
    """
    zeta = _damping_ratio(m_eff, kn, gn)
    with np.errstate(invalid="ignore"):
        out = np.pi / (np.sqrt(np.asarray(kn) / np.asarray(m_eff)) * np.sqrt(1.0 - zeta**2))
    return float(out) if np.ndim(out) == 0 else out


def restitution(m_eff: ArrayLike, kn: ArrayLike, gn: ArrayLike) -> float | NDArray:
    r"""Normal restitution coefficient [-] of the linear spring--dashpot,
    :math:`\exp(-\pi\zeta/\sqrt{1-\zeta^2})`; 0 when overdamped (ζ >= 1)."""
    zeta = _damping_ratio(m_eff, kn, gn)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(zeta < 1, np.exp(-np.pi * zeta / np.sqrt(1.0 - zeta**2)), 0.0)
    return float(out) if np.ndim(out) == 0 else out


@dataclass(frozen=True)
class Physics:
    """Scalars of the contact law, the box, the water and the shaking (SI units)."""

    kn: float  #: normal stiffness [N m-1]
    gn: float  #: normal dashpot [N s m-1]
    kt: float  #: tangential stiffness [N m-1]
    gt: float  #: tangential dashpot [N s m-1]
    mu: float  #: grain-grain and grain-intruder friction [-]
    mu_wall: float  #: body-wall friction [-]
    width: float  #: box width [m]
    height: float  #: side-wall height [m]
    thickness: float  #: disk thickness [m]
    g: float = 9.81  #: gravity [m s-2]
    water: bool = False  #: buoyancy on/off
    level: float = 0.0  #: water level above the floor [m]
    rho_w: float = 1000.0  #: water density [kg m-3]
    gradient: bool = False  #: horizontal fluid pressure gradient ρ_w a(t)
    a0: float = 0.0  #: shaking acceleration amplitude Γ g [m s-2]
    omega: float = 0.0  #: shaking angular frequency [rad s-1]
    ramp: float = 0.0  #: amplitude ramp duration [s]
    max_overlap: float = 0.1  #: guard: overlap / smaller radius [-]


class Engine:
    """State and time loop of a 2D DEM of disks (grains, optionally one intruder, 3 walls).

    Parameters
    ----------
    pos : (n, 2) array     centres [m] (x from the left wall, y from the floor)
    radius : (n,) array    radii [m]
    density : (n,) array   densities [kg m-3]; masses are ρ π r² t (disks of thickness t)
    physics : Physics
    n_grains : int         bodies 0..n_grains-1 are grains; a last body is the intruder
    dt : float, optional   time step [s]; default dt_fraction × the shortest contact time
    dt_fraction : float    see the module docstring
    skin : float           neighbour-list skin [m]
    threads : int          >1 splits the pair forces over numba threads (deterministic per
                           thread count)
    vel, omega : arrays, optional  initial velocities [m s-1], spins [rad s-1]
    rotation_locked : (n,) bool, optional  bodies that do not rotate (infinite inertia)
    sort : bool, optional  reorder the grains along a Morton curve for cache locality (default:
                           when there are more than 4096); ``engine.order`` maps engine bodies
                           to input bodies

    Inputs may be read-only (pandas/xarray hand those out): the engine keeps its own copies.
    """

    def __init__(
        self,
        pos: ArrayLike,
        radius: ArrayLike,
        density: ArrayLike,
        physics: Physics,
        n_grains: int | None = None,
        *,
        dt: float | None = None,
        dt_fraction: float = 0.02,
        skin: float | None = None,
        threads: int = 1,
        vel: ArrayLike | None = None,
        omega: ArrayLike | None = None,
        rotation_locked: ArrayLike | None = None,
        sort: bool | None = None,
    ) -> None:
        self.pos = np.array(pos, dtype=np.float64, order="C", copy=True).reshape(-1, 2)
        n = self.pos.shape[0]
        self.radius = np.array(radius, dtype=np.float64, copy=True).reshape(n)
        dens = np.array(np.broadcast_to(np.asarray(density, dtype=np.float64), (n,)))
        if n == 0:
            raise ValueError("pos must hold at least one body")
        if not (np.all(self.radius > 0) and np.all(np.isfinite(self.pos))):
            raise ValueError("radius out of domain: allowed > 0 (and finite positions)")
        if not np.all(dens > 0):
            raise ValueError("density out of domain: allowed > 0 kg m-3")
        self.n_grains = n if n_grains is None else int(n_grains)
        if not n - 1 <= self.n_grains <= n:
            raise ValueError(f"n_grains out of domain: allowed {n - 1} or {n}")
        self.physics = physics
        self.mass = dens * np.pi * self.radius**2 * physics.thickness
        self.inv_mass = 1.0 / self.mass
        inertia = 0.5 * self.mass * self.radius**2
        self.inv_inertia = 1.0 / inertia
        if rotation_locked is not None:
            locked = np.broadcast_to(np.asarray(rotation_locked, dtype=bool), (n,))
            self.inv_inertia[locked] = 0.0
        self.vel = np.zeros((n, 2)) if vel is None else np.array(vel, dtype=np.float64)
        self.vel = np.ascontiguousarray(self.vel.reshape(n, 2))
        self.omega = np.zeros(n) if omega is None else np.array(omega, dtype=np.float64)
        self.omega = np.ascontiguousarray(self.omega.reshape(n))
        #: body i of the engine is body order[i] of the input (identity unless sorted)
        self.order = np.arange(n)
        if sort is None:
            sort = self.n_grains > SORT_MIN_GRAINS
        if sort:
            self._sort_bodies()
        self.force = np.zeros((n, 2))
        self._vpred = np.zeros((n, 2))
        self._wpred = np.zeros(n)
        self.torque = np.zeros(n)
        self.wall_xi = np.zeros((n, 3))
        self.t = 0.0
        self.steps = 0
        grain_r = self.radius[: self.n_grains] if self.n_grains else self.radius
        self.skin = float(skin) if skin is not None else 0.4 * float(np.mean(grain_r))
        self.dt = float(dt) if dt is not None else dt_fraction * self.shortest_contact_time()
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise ValueError(f"dt out of domain: allowed > 0 s, got {self.dt}")
        self.threads = int(threads)
        if self.threads < 1:
            raise ValueError("threads out of domain: allowed >= 1")
        self._alloc_lists()
        self._fbuf = np.zeros((self.threads if self.threads > 1 else 1, self.n_grains, 2))
        self._tbuf = np.zeros((self._fbuf.shape[0], self.n_grains))
        self._set_par()
        self.rebuild()
        self._refresh_forces()

    # setup --------------------------------------------------------------------------------
    def _sort_bodies(self) -> None:
        """Reorder the grains along a Morton (Z) curve of 2-d̄ cells, for memory locality of the
        neighbour loops (the intruder stays last). Done once, before any list exists."""
        ng = self.n_grains
        d = 4.0 * float(np.mean(self.radius[:ng]))
        cx = np.clip((self.pos[:ng, 0] / d).astype(np.int64), 0, 0xFFFF)
        cy = np.clip((self.pos[:ng, 1] / d).astype(np.int64), 0, 0xFFFF)
        key = np.zeros(ng, dtype=np.int64)
        for bit in range(16):
            key |= ((cx >> bit) & 1) << (2 * bit)
            key |= ((cy >> bit) & 1) << (2 * bit + 1)
        perm = np.concatenate([np.argsort(key, kind="stable"), np.arange(ng, self.n_bodies)])
        for name in ("pos", "radius", "vel", "omega", "mass", "inv_mass", "inv_inertia"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[perm]))
        self.order = perm

    @property
    def n_bodies(self) -> int:
        return self.pos.shape[0]

    @property
    def has_intruder(self) -> bool:
        return self.n_bodies > self.n_grains

    def shortest_contact_time(self) -> float:
        """Undamped contact time of the lightest pair (grain-grain, grain-wall) [s]."""
        m = self.mass[: max(self.n_grains, 1)]
        m_eff = np.min(m) / 2.0 if self.n_grains >= 2 else np.min(self.mass)
        return float(np.pi * np.sqrt(m_eff / self.physics.kn))

    def _alloc_lists(self) -> None:
        ng = self.n_grains
        cap = 8 * ng + 64
        self.nbr_start = np.zeros(ng + 1, dtype=np.int64)
        self.nbr_j = np.zeros(cap, dtype=np.int64)
        self.nbr_xi = np.zeros(cap)
        self._old_start = np.zeros(ng + 1, dtype=np.int64)
        self._old_j = np.zeros(cap, dtype=np.int64)
        self._old_xi = np.zeros(cap)
        if self.has_intruder:
            ratio = self.radius[-1] / max(float(np.min(self.radius[:ng], initial=1.0)), 1e-300)
            icap = int(8 * (ratio + 2)) + 64
        else:
            icap = 1
        self.int_j = np.zeros(icap, dtype=np.int64)
        self.int_xi = np.zeros(icap)
        self._old_int_j = np.zeros(icap, dtype=np.int64)
        self._old_int_xi = np.zeros(icap)
        self.pos_build = self.pos.copy()
        self.ist = np.zeros(K.I_SIZE, dtype=np.int64)
        self.diag = np.zeros(K.D_SIZE)
        rmax = float(np.max(self.radius[:ng], initial=self.radius[0]))
        self.cell = 2.0 * rmax + self.skin
        top = max(self.physics.height, float(np.max(self.pos[:, 1])) + rmax)
        self.ncx = max(1, int(np.ceil(self.physics.width / self.cell)))
        self.ncy = max(1, int(np.ceil(top / self.cell)))
        self.cell_head = np.full(self.ncx * self.ncy, -1, dtype=np.int64)
        self.cell_next = np.full(max(ng, 1), -1, dtype=np.int64)

    def _set_par(self) -> None:
        p = self.physics
        par = np.zeros(K.P_SIZE)
        par[K.P_KN], par[K.P_GN], par[K.P_KT], par[K.P_GT] = p.kn, p.gn, p.kt, p.gt
        par[K.P_MU], par[K.P_MU_WALL], par[K.P_G] = p.mu, p.mu_wall, p.g
        par[K.P_LEVEL], par[K.P_RHO_W], par[K.P_THICK] = p.level, p.rho_w, p.thickness
        par[K.P_WIDTH], par[K.P_A0], par[K.P_OMEGA], par[K.P_RAMP] = p.width, p.a0, p.omega, p.ramp
        par[K.P_DT], par[K.P_GRADIENT], par[K.P_WATER] = self.dt, float(p.gradient), float(p.water)
        par[K.P_MAX_OVERLAP], par[K.P_SKIN], par[K.P_CELL] = p.max_overlap, self.skin, self.cell
        par[K.P_NCX], par[K.P_NCY] = self.ncx, self.ncy
        v_shake = p.a0 / p.omega if p.omega > 0 else 0.0
        scale = float(np.sum(self.mass)) * (p.g * max(p.height, self.cell) + v_shake**2)
        ke = float(K.kinetic_energy(self.vel, self.omega, self.mass, self.inv_inertia))
        # an explosion: ten times the energy a body can gain by falling the box height, being
        # shaken, or carrying the kinetic energy it has now
        par[K.P_KE_LIMIT] = KE_GUARD_FACTOR * (scale + ke)
        self.par = par

    def set_dt_fraction(self, fraction: float) -> None:
        """Time step dt = ``fraction`` × the shortest contact time, from now on."""
        if not (0 < fraction <= 1):
            raise ValueError(f"fraction out of domain: allowed in (0, 1], got {fraction!r}")
        self.dt = float(fraction) * self.shortest_contact_time()
        self._set_par()

    def set_physics(self, **changes: float | bool) -> None:
        """Change physics scalars (water level, shaking, ...) between two runs."""
        self.physics = replace(self.physics, **changes)
        self._set_par()
        self._refresh_forces()

    # kernels ------------------------------------------------------------------------------
    def _grow(self) -> None:
        need, need_int = int(self.ist[K.I_NEED_NBR]), int(self.ist[K.I_NEED_INT])
        if need > self.nbr_j.shape[0]:
            cap = int(need * 1.5) + 64
            for name in ("nbr_j", "_old_j"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.zeros(cap - a.size, np.int64)]))
            for name in ("nbr_xi", "_old_xi"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.zeros(cap - a.size)]))
        if need_int > self.int_j.shape[0]:
            cap = int(need_int * 1.5) + 16
            for name in ("int_j", "_old_int_j"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.zeros(cap - a.size, np.int64)]))
            for name in ("int_xi", "_old_int_xi"):
                a = getattr(self, name)
                setattr(self, name, np.concatenate([a, np.zeros(cap - a.size)]))

    def rebuild(self) -> None:
        """Rebuild the neighbour lists (growing them when needed), carrying the histories."""
        while True:
            st = K.rebuild(
                self.pos,
                self.radius,
                self.n_grains,
                self.n_bodies,
                self.nbr_start,
                self.nbr_j,
                self.nbr_xi,
                self._old_start,
                self._old_j,
                self._old_xi,
                self.int_j,
                self.int_xi,
                self._old_int_j,
                self._old_int_xi,
                self.pos_build,
                self.cell_head,
                self.cell_next,
                self.par,
                self.ist,
            )
            if st == K.OK:
                return
            self._grow()

    def compute_forces(self, predicted: bool = False) -> int:
        """Forces at the current positions; ``predicted``: with the velocities predicted by the
        last drift (inside a step) instead of the current ones."""
        vel, omega = (self._vpred, self._wpred) if predicted else (self.vel, self.omega)
        return K.compute_forces(
            self.pos,
            vel,
            omega,
            self.force,
            self.torque,
            self.radius,
            self.mass,
            self.n_grains,
            self.n_bodies,
            self.nbr_start,
            self.nbr_j,
            self.nbr_xi,
            self.int_j,
            self.int_xi,
            self.wall_xi,
            self.par,
            self.ist,
            self.diag,
            self.t,
        )

    def _refresh_forces(self) -> None:
        """Forces of the current state without advancing the tangential histories."""
        saved = (self.nbr_xi.copy(), self.int_xi.copy(), self.wall_xi.copy())
        self.compute_forces()
        self.nbr_xi[:], self.int_xi[:], self.wall_xi[:] = saved

    def _check(self, status: int) -> None:
        if status == K.GUARD_OVERLAP:
            raise DEMGuardError(
                f"overlap reached {self.diag[K.D_MAX_OVERLAP]:.3g} of a radius (limit "
                f"{self.physics.max_overlap:g}) at t = {self.t:.6g} s, step {self.steps}: the "
                f"time step dt = {self.dt:.3g} s is too large for the contact time "
                f"{self.shortest_contact_time():.3g} s, or the stiffness too small for the load"
            )
        if status == K.GUARD_ENERGY:
            raise DEMGuardError(
                f"kinetic energy exploded ({self.diag[K.D_KE]:.3g} J > limit "
                f"{self.par[K.P_KE_LIMIT]:.3g} J) at t = {self.t:.6g} s, step {self.steps}: "
                f"reduce dt (now {self.dt:.3g} s)"
            )

    def step(self, nsteps: int) -> None:
        """Advance ``nsteps`` time steps (raises DEMGuardError when a guard fires)."""
        left = int(nsteps)
        while left > 0:
            t0 = self.t
            if self.threads > 1:
                done, st = K.run_steps_threaded(
                    self.pos,
                    self.vel,
                    self.omega,
                    self.force,
                    self.torque,
                    self.radius,
                    self.mass,
                    self.inv_mass,
                    self.inv_inertia,
                    self.n_grains,
                    self.nbr_start,
                    self.nbr_j,
                    self.nbr_xi,
                    self._old_start,
                    self._old_j,
                    self._old_xi,
                    self.int_j,
                    self.int_xi,
                    self._old_int_j,
                    self._old_int_xi,
                    self.wall_xi,
                    self.pos_build,
                    self.cell_head,
                    self.cell_next,
                    self._vpred,
                    self._wpred,
                    self.par,
                    self.ist,
                    self.diag,
                    t0,
                    left,
                    self._fbuf,
                    self._tbuf,
                    self.threads,
                )
            else:
                done, st = K.run_steps(
                    self.pos,
                    self.vel,
                    self.omega,
                    self.force,
                    self.torque,
                    self.radius,
                    self.mass,
                    self.inv_mass,
                    self.inv_inertia,
                    self.n_grains,
                    self.nbr_start,
                    self.nbr_j,
                    self.nbr_xi,
                    self._old_start,
                    self._old_j,
                    self._old_xi,
                    self.int_j,
                    self.int_xi,
                    self._old_int_j,
                    self._old_int_xi,
                    self.wall_xi,
                    self.pos_build,
                    self.cell_head,
                    self.cell_next,
                    self._vpred,
                    self._wpred,
                    self.par,
                    self.ist,
                    self.diag,
                    t0,
                    left,
                )
            self.steps += done
            self.t = t0 + done * self.dt
            left -= done
            if st == K.NEED_CAPACITY:  # the step stopped after its drift: finish it
                self._grow()
                self.rebuild()
                self.steps += 1
                self.t = t0 + (done + 1) * self.dt
                left -= 1
                st = self.compute_forces(predicted=True)
                K.kick(
                    self.vel,
                    self.omega,
                    self.force,
                    self.torque,
                    self.inv_mass,
                    self.inv_inertia,
                    0.5 * self.dt,
                )
            self._check(st)

    # observables of the state -------------------------------------------------------------
    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy [J] in the box frame."""
        return float(K.kinetic_energy(self.vel, self.omega, self.mass, self.inv_inertia))

    def contact_count(self) -> int:
        """Number of grain-grain pairs in contact (overlap > 0)."""
        i = np.repeat(np.arange(self.n_grains), np.diff(self.nbr_start))
        j = self.nbr_j[: self.nbr_start[-1]]
        d = np.hypot(*(self.pos[j] - self.pos[i]).T)
        return int(np.count_nonzero(d < self.radius[i] + self.radius[j]))

    def floor_force(self) -> float:
        """Total normal force on the floor at the last step [N]."""
        return float(self.diag[K.D_FLOOR])

    def reset_floor_average(self) -> None:
        self.diag[K.D_FLOOR_SUM] = 0.0
        self.diag[K.D_FLOOR_N] = 0.0

    def floor_force_average(self) -> float:
        """Mean floor normal force since :meth:`reset_floor_average` [N]."""
        n = self.diag[K.D_FLOOR_N]
        return float(self.diag[K.D_FLOOR_SUM] / n) if n else float("nan")

    # state I/O ----------------------------------------------------------------------------
    _STATE_KEYS = (
        "pos",
        "vel",
        "omega",
        "wall_xi",
        "nbr_start",
        "nbr_j",
        "nbr_xi",
        "int_j",
        "int_xi",
        "radius",
        "mass",
    )

    def state(self) -> dict[str, NDArray]:
        """Copies of the arrays that define the mechanical state (for :meth:`load_state`)."""
        out = {k: np.array(getattr(self, k)) for k in self._STATE_KEYS}
        out["n_int"] = np.array(self.ist[K.I_NINT])
        out["n_grains"] = np.array(self.n_grains)
        return out

    def load_state(self, state: dict[str, NDArray]) -> None:
        """Restore positions, velocities and contact histories saved by :meth:`state`."""
        if int(state["n_grains"]) != self.n_grains or state["pos"].shape != self.pos.shape:
            raise ValueError("state does not match this engine (body count differs)")
        self.pos[:] = state["pos"]
        self.vel[:] = state["vel"]
        self.omega[:] = state["omega"]
        self.wall_xi[:] = state["wall_xi"]
        m = int(state["nbr_start"][-1])
        if m > self.nbr_j.size or int(state["n_int"]) > self.int_j.size:
            self.ist[K.I_NEED_NBR] = m
            self.ist[K.I_NEED_INT] = int(state["n_int"])
            self._grow()
        self.nbr_start[:] = state["nbr_start"]
        self.nbr_j[:m] = state["nbr_j"][:m]
        self.nbr_xi[:m] = state["nbr_xi"][:m]
        ni = int(state["n_int"])
        self.int_j[:ni] = state["int_j"][:ni]
        self.int_xi[:ni] = state["int_xi"][:ni]
        self.ist[K.I_NINT] = ni
        self.rebuild()  # history carried over from the loaded lists
        self._refresh_forces()
