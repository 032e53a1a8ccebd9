r"""Pore water with mass and Darcy drag for a bed periodic in x, shaken horizontally.

The water is described, as far as such a bed needs, by its mean horizontal velocity in each
horizontal layer of thickness ``h`` from the floor to the water level, :math:`u_l(t)` in the
box frame. No wall pushes the water of a laterally periodic bed and nothing depends on x,
so there is no mean horizontal pressure gradient; the water of layer l (mass :math:`M_l`)
obeys

.. math::
    M_l\,\dot u_l = -M_l\,a_{box}(t) + C_l\,(\bar v_l - u_l),\qquad
    C_l = \sum_i c_{il},\quad c_{il} = \frac{\beta_l\,t\,a_{il}}{1-\Phi_l},\quad
    \beta_l = \frac{\Phi_l^2\,\eta}{k_l},\quad \bar v_l = \sum_i c_{il} v_i / C_l

(box-frame pseudo-force, Darcy drag per unit volume :math:`\beta(\bar v_s - u)`; e.g.
Jackson 2000, *The Dynamics of Fluidized Particles*, eq 2.3, or Biot 1956, J. Acoust. Soc. Am.
28, 168, the low-frequency friction term), where :math:`a_{il}` is the area of body i inside
layer l and under water, t the disk thickness, :math:`\Phi_l` the layer's pore fraction and
:math:`k_l` its permeability: given, or Kozeny--Carman
:math:`k = d^2\Phi^3/(180(1-\Phi)^2)` (Carman 1937, Trans. Inst. Chem. Eng. 15, 150);
:math:`\bar v_l` is the skeleton's mean velocity in the layer (the bodies' velocities weighted
by their immersed area there, through :math:`c_{il}`). Each body receives its share of the
opposite drag, :math:`\sum_l c_{il}(u_l - \bar v_l)`: the drag acts on the relative motion of
water and skeleton of a layer, not on the shearing of the skeleton inside it (a drag on each
grain's own velocity would add an artificial shear viscosity ~ β h²). Momentum is exchanged
exactly (the impulses are summed per layer and taken from its water at the update), and the
drag dissipates :math:`\sum_l C_l(u_l - \bar v_l)^2 \ge 0`. Vertical buoyancy stays that of
:mod:`.body_forces`. Water displaced between layers when the porosity changes is not
tracked (each layer keeps its velocity when its mass is recomputed).

Optional (``shear``): the layers exchange momentum by the water's shear stress (Brinkman
1949, Appl. Sci. Res. A1, 27, with the effective viscosity :math:`\eta/\Phi` of the
superficial velocity :math:`q = \Phi u`, so that :math:`\tau = \eta\,\partial u/\partial z`
in a uniform bed): :math:`\tau_{l+1/2} = (\eta/\bar\Phi)(q_{l+1} - q_l)/\Delta z`
between layer centres, no slip on the floor (at rest in the box frame), a free surface at the
water level. Its dissipation goes to ``energy[3]``; :func:`viscous_exchange`.

A 2D disk packing has a pore fraction near 0.18; ``extra_pore`` χ adds χ times the solid area
to each layer's pore area, so that the water's mass and the drag stand for a 3D-like pore
space: a bulk layer of 2D pore fraction :math:`\Phi_2` then has
:math:`\Phi' = (\Phi_2 + \chi(1-\Phi_2))/(1 + \chi(1-\Phi_2))`.

Time stepping (explicit, every ``interval`` steps of the grains): the bodies receive the drag
of the layer velocities of the last update at every step (velocities predicted at the full
step, as the contacts); :func:`fluid_advance` sums these impulses per layer and, every
``interval`` steps, takes them from the layers' water, adds the pseudo-force impulse
:math:`-M_l\Delta v_{box}` and recomputes the layers (pore fractions, masses, couplings) from
the positions. The update is stable while
:math:`x_l = \Delta t_c\,C_l\,(1/M_l + 1/M_{s,l}) < 1` (:data:`FLUID_STABILITY`;
:math:`M_{s,l}` the bodies' mass share in the layer) and :math:`dt\,C_l/M_{s,l} < 1`; beyond,
the pass returns GUARD_FLUID before anything blows up.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._jit import jit
from .body_forces import segment_area, shaking_acceleration
from .status import GUARD_FLUID, OK

#: Kozeny--Carman constant of k = d² Φ³ / (K (1 - Φ)²) (Carman 1937) [-]
KOZENY_CARMAN = 180.0
#: the explicit coupling is refused when Δt_c C (1/M + 1/M_s) or dt c_i/m_i reaches this [-]
FLUID_STABILITY = 1.0


class Fluid(NamedTuple):
    """State and parameters of the layered pore water (SI units); see the module docstring."""

    velocity: NDArray  #: (L,) u_l, mean horizontal water velocity of each layer, box frame
    mass: NDArray  #: (L,) M_l at the last update [kg]
    coupling: NDArray  #: (L,) C_l = Σ_i c_il at the last update [kg s-1]
    solid_area: NDArray  #: (L,) immersed area of the bodies in each layer [m2]
    solid_mass: NDArray  #: (L,) mass share M_s,l of the bodies in each layer [kg]
    porosity: NDArray  #: (L,) Φ'_l at the last update [-]
    impulse: NDArray  #: (L,) impulse the bodies took from each layer since the update [N s]
    relative: NDArray  #: (L,) scratch: u_l − v̄_l of the last force evaluation [m s-1]
    body_layer: NDArray  #: (n,) int64: first layer a body reaches
    body_area: NDArray  #: (n, S) its immersed area in that layer and the next ones [m2]
    body_coupling: NDArray  #: (n, S) c_il of those layers [kg s-1]
    #: (3,) accumulated drag dissipation Σ_l C_l (u_l − v̄_l)² dt, work of the box-frame
    #: pseudo-force on the water (at each update, −M_l Δv_box times the mean of u_l before and
    #: after) and on the bodies (Σ −m_i a_box v_i dt), and the shear stress's dissipation
    #: (``shear``), since the fluid was set [J]
    energy: NDArray
    box_velocity: NDArray  #: (2,) box velocity ∫a dt since the start, and since the update
    counter: NDArray  #: (2,) int64: steps since the last update, updates so far
    stability: NDArray  #: (3,) largest x_l, dt C_l/M_s,l and shear number of the last update [-]
    layer: float  #: layer thickness h [m]
    level: float  #: water level [m]
    width: float  #: box width (the period) [m]
    thickness: float  #: disk thickness t [m]
    rho_w: float  #: water density [kg m-3]
    viscosity: float  #: dynamic viscosity η [Pa s]
    permeability: float  #: k [m2]; <= 0: Kozeny--Carman from each layer's Φ'
    diameter: float  #: grain diameter of Kozeny--Carman [m]
    extra_pore: float  #: χ, pore area added per unit solid area [-]
    interval: int  #: steps of the grains per update of the water
    shear: bool = False  #: the layers' shear stress (Brinkman), see the module docstring


def new_fluid(
    n_bodies: int,
    max_radius: float,
    *,
    layer: float,
    level: float,
    width: float,
    thickness: float,
    rho_w: float,
    viscosity: float,
    permeability: float,
    diameter: float,
    extra_pore: float,
    interval: int,
    shear: bool = False,
) -> Fluid:
    """A fluid at rest in the box frame (layers set at the first :func:`fluid_update`)."""
    n_layers = max(1, math.ceil(level / layer - 1e-12))
    span = int(2.0 * max_radius / layer) + 2
    z = np.zeros(n_layers)
    return Fluid(
        velocity=z.copy(),
        mass=z.copy(),
        coupling=z.copy(),
        solid_area=z.copy(),
        solid_mass=z.copy(),
        porosity=np.ones(n_layers),
        impulse=z.copy(),
        relative=z.copy(),
        body_layer=np.zeros(n_bodies, dtype=np.int64),
        body_area=np.zeros((n_bodies, span)),
        body_coupling=np.zeros((n_bodies, span)),
        energy=np.zeros(4),
        box_velocity=np.zeros(2),
        counter=np.zeros(2, dtype=np.int64),
        stability=np.zeros(3),
        layer=float(layer),
        level=float(level),
        width=float(width),
        thickness=float(thickness),
        rho_w=float(rho_w),
        viscosity=float(viscosity),
        permeability=float(permeability),
        diameter=float(diameter),
        extra_pore=float(extra_pore),
        interval=int(interval),
        shear=bool(shear),
    )


@jit
def layer_drag_coefficient(porosity, fl):
    """β_l t / (1 - Φ_l): the coupling per unit immersed body area of a layer [kg m-2 s-1].

    β = Φ² η / k; with Kozeny--Carman β/(1-Φ) = K η (1-Φ) / (d² Φ). 0 where Φ >= 1.
    """
    if porosity >= 1.0 or porosity <= 0.0:
        return 0.0
    if fl.permeability > 0.0:
        beta = porosity * porosity * fl.viscosity / fl.permeability
        return beta * fl.thickness / (1.0 - porosity)
    d2 = fl.diameter * fl.diameter
    return KOZENY_CARMAN * fl.viscosity * (1.0 - porosity) * fl.thickness / (d2 * porosity)


@jit
def _layer_areas(bodies, fl):
    """Per body: its first layer and its immersed area in each layer it reaches; per layer:
    the bodies' area and mass share."""
    pos, rad, mass = bodies.position, bodies.radius, bodies.mass
    h, level = fl.layer, fl.level
    n_layers = fl.velocity.shape[0]
    span = fl.body_area.shape[1]
    fl.solid_area[:] = 0.0
    fl.solid_mass[:] = 0.0
    for i in range(mass.shape[0]):
        y = pos[i, 1]
        r = rad[i]
        bottom = y - r
        l0 = min(max(math.floor(bottom / h), 0), n_layers - 1)
        fl.body_layer[i] = l0
        for s in range(span):
            fl.body_area[i, s] = 0.0
        if bottom >= level:
            continue
        share = mass[i] / (math.pi * r * r)
        for s in range(span):
            q = l0 + s
            if q >= n_layers:
                break
            z0 = q * h if q > 0 else min(bottom, 0.0)
            z1 = min((q + 1) * h, level) if q < n_layers - 1 else level
            if z0 >= y + r:
                break
            a = segment_area(r, z1 - bottom) - segment_area(r, z0 - bottom)
            if a > 0.0:
                fl.body_area[i, s] = a
                fl.solid_area[q] += a
                fl.solid_mass[q] += share * a


@jit
def viscous_exchange(fl, span, apply=True):
    """The shear stress's momentum exchange between the layers over ``span`` seconds (explicit,
    with the velocities before it): adds it to ``fl.velocity`` and its dissipation to
    ``fl.energy[3]`` (``apply``; else changes nothing); returns its stability number, the
    largest span Σ(η_e W t/Δz)/M_l over the layers (explicit diffusion: :func:`fluid_update`
    refuses it from FLUID_STABILITY/2).

    Layer l spans [l h, min((l+1) h, level)]; centres Δz apart, the floor half a layer below
    the first centre (no slip, u = 0 in the box frame), nothing above the top (free surface).
    """
    n_layers = fl.velocity.shape[0]
    h, level = fl.layer, fl.level
    wt = fl.width * fl.thickness
    u, phi, mass = fl.velocity, fl.porosity, fl.mass
    force = np.zeros(n_layers)
    conduct = np.zeros(n_layers)  # Σ of the faces' η_e W t / Δz of each layer
    for q in range(n_layers):  # face q: below layer q (q = 0: the floor)
        hq = max(min(h, level - q * h), 0.0)
        if q == 0:
            dz = 0.5 * hq
            if not dz > 0.0:
                continue
            g = fl.viscosity * wt / dz  # η_e Φ_0 = η: the floor's q = 0
            tau = -g * u[0]
            force[0] += tau
            conduct[0] += g
            continue
        hp = max(min(h, level - (q - 1) * h), 0.0)
        dz = 0.5 * (hp + hq)
        if not dz > 0.0:
            continue
        pbar = 0.5 * (phi[q - 1] + phi[q])
        g = fl.viscosity / pbar * wt / dz
        tau = g * (phi[q] * u[q] - phi[q - 1] * u[q - 1])  # on layer q-1, - on layer q
        force[q - 1] += tau
        force[q] -= tau
        conduct[q - 1] += g * phi[q - 1]
        conduct[q] += g * phi[q]
    worst = 0.0
    diss = 0.0
    for q in range(n_layers):
        if mass[q] > 0.0:
            diss -= force[q] * u[q] * span
            worst = max(worst, span * conduct[q] / mass[q])
    if not apply:
        return worst
    for q in range(n_layers):
        if mass[q] > 0.0:
            u[q] += span * force[q] / mass[q]
    fl.energy[3] += diss
    return worst


@jit
def fluid_update(bodies, fl, dt):
    """Take the bodies' impulses of the interval from the layers' water and add the
    pseudo-force impulse (with the layers of the last update), then recompute the layers and
    the couplings from the positions. Returns OK or GUARD_FLUID."""
    n_layers = fl.velocity.shape[0]
    h, level, width, t = fl.layer, fl.level, fl.width, fl.thickness
    dv = fl.box_velocity[1]
    fl.box_velocity[1] = 0.0
    work = 0.0
    for q in range(n_layers):
        m = fl.mass[q]
        u0 = fl.velocity[q]
        if m > 0.0:
            fl.velocity[q] += -dv - fl.impulse[q] / m
        else:
            fl.velocity[q] += -dv
        work -= m * dv * 0.5 * (u0 + fl.velocity[q])  # pseudo-force work, midpoint
        fl.impulse[q] = 0.0
    fl.energy[1] += work
    if fl.shear:
        viscous_exchange(fl, fl.interval * dt)
    _layer_areas(bodies, fl)
    chi = fl.extra_pore
    for q in range(n_layers):
        hl = min(h, level - q * h)
        full = width * max(hl, 0.0)
        solid = min(fl.solid_area[q], full)
        pore = full - solid + chi * solid
        fl.porosity[q] = pore / (full + chi * solid) if full > 0.0 else 1.0
        fl.mass[q] = fl.rho_w * t * pore
        fl.coupling[q] = 0.0
    span = fl.body_area.shape[1]
    for i in range(fl.body_layer.shape[0]):
        l0 = fl.body_layer[i]
        for s in range(span):
            a = fl.body_area[i, s]
            c = 0.0
            if a > 0.0:
                c = layer_drag_coefficient(fl.porosity[l0 + s], fl) * a
                fl.coupling[l0 + s] += c
            fl.body_coupling[i, s] = c
    interval = fl.interval * dt
    worst = 0.0
    worst_body = 0.0
    for q in range(n_layers):
        m, ms, c = fl.mass[q], fl.solid_mass[q], fl.coupling[q]
        if m > 0.0 and c > 0.0:
            worst = max(worst, interval * c * (1.0 / m + (1.0 / ms if ms > 0.0 else 0.0)))
            if ms > 0.0:
                worst_body = max(worst_body, dt * c / ms)
    fl.stability[0] = worst
    fl.stability[1] = worst_body
    shear_number = viscous_exchange(fl, interval, False) if fl.shear else 0.0
    fl.stability[2] = shear_number
    fl.counter[1] += 1
    stable = shear_number < 0.5 * FLUID_STABILITY
    if not (worst < FLUID_STABILITY and worst_body < FLUID_STABILITY and stable):
        return GUARD_FLUID
    return OK


@jit
def fluid_forces(bodies, fl):
    """Add the drag Σ_l c_il (u_l − v̄_l) to ``bodies.force`` (x) and keep u_l − v̄_l in
    ``fl.relative``; nothing without a fluid."""
    if fl is None:
        return
    vel, frc = bodies.predicted_velocity, bodies.force
    c, lay, rel = fl.body_coupling, fl.body_layer, fl.relative
    span = c.shape[1]
    rel[:] = 0.0
    for i in range(lay.shape[0]):
        l0 = lay[i]
        for s in range(span):
            if c[i, s] > 0.0:
                rel[l0 + s] += c[i, s] * vel[i, 0]
    for q in range(rel.shape[0]):
        cq = fl.coupling[q]
        rel[q] = fl.velocity[q] - rel[q] / cq if cq > 0.0 else 0.0
    for i in range(lay.shape[0]):
        l0 = lay[i]
        f = 0.0
        for s in range(span):
            if c[i, s] > 0.0:
                f += c[i, s] * rel[l0 + s]
        frc[i, 0] += f


@jit
def fluid_advance(bodies, fl, settings, t):
    """The water's part of a step ending at time ``t`` (after :func:`fluid_forces`): add the
    step's drag impulses and energies; every ``interval`` steps, :func:`fluid_update`.

    Returns OK, or GUARD_FLUID (see the module docstring); OK without a fluid.
    """
    if fl is None:
        return OK
    dt = settings.dt
    p = settings.physics
    a_box = shaking_acceleration(t, p.a0, p.omega, p.ramp)
    vel, mass = bodies.predicted_velocity, bodies.mass
    work_bodies = 0.0
    for i in range(mass.shape[0]):
        work_bodies -= mass[i] * a_box * vel[i, 0]
    diss = 0.0
    for q in range(fl.velocity.shape[0]):
        f = fl.coupling[q] * fl.relative[q]  # drag on the layer's bodies
        fl.impulse[q] += f * dt
        diss += f * fl.relative[q]
    fl.energy[0] += diss * dt
    fl.energy[2] += work_bodies * dt
    fl.box_velocity[0] += a_box * dt
    fl.box_velocity[1] += a_box * dt
    fl.counter[0] += 1
    if fl.counter[0] >= fl.interval:
        fl.counter[0] = 0
        return fluid_update(bodies, fl, dt)
    return OK
