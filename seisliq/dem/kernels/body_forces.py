r"""Forces on each body from the box and the fluid: gravity, buoyancy, the fluid's horizontal
pressure gradient (option), the shaking pseudo-force and the three walls.

* gravity :math:`-m g\,\hat y`;
* Archimedes buoyancy :math:`\rho_w g\,t\,A_{im}` on the part of the disk below the water level
  (partial immersion: the circular segment :math:`A_{im}`);
* shaking as a pseudo-force :math:`-m\,a_{box}(t)` in the box frame,
  :math:`a_{box} = A\,\min(t/t_{ramp}, 1)\sin\omega t`;
* the fluid's horizontal pressure gradient :math:`+\rho_w t A_{im}\,a_{box}(t)` (off in the
  paper's model);
* the floor, left and right walls: contacts of :mod:`.contact` with a body at rest.

Each is a small inlined function; :func:`body_forces` adds them up per body in this order.
"""

from __future__ import annotations

import math

from .._jit import jit_inline
from .contact import contact_law, unsigned_range, wall_force

#: index of the floor in the wall histories; then the left and the right wall
FLOOR = 0
#: outward normals of the floor, left and right walls seen from a body (x and y components)
WALL_NX = (0.0, -1.0, 1.0)
WALL_NY = (-1.0, 0.0, 0.0)


@jit_inline
def segment_area(r, s):
    """Area of the part of a disk of radius ``r`` below a line ``s`` above its bottom [m2]."""
    if s <= 0.0:
        return 0.0
    if s >= 2.0 * r:
        return math.pi * r * r
    h = r - s
    return r * r * math.acos(h / r) - h * math.sqrt(max(0.0, 2.0 * r * s - s * s))


@jit_inline
def shaking_acceleration(t, a0, omega, ramp):
    """Box acceleration a_box(t) = a0 · min(t/ramp, 1) · sin(ωt) [m s-2]."""
    if a0 == 0.0:
        return 0.0
    w = 1.0 if (ramp <= 0.0 or t >= ramp) else t / ramp
    return a0 * w * math.sin(omega * t)


@jit_inline
def gravity(mass, g):
    """Weight, vertical [N]."""
    return -mass * g


@jit_inline
def shaking_pseudo_force(mass, a_box):
    """Inertial force of the box frame, horizontal [N]."""
    return -mass * a_box


@jit_inline
def immersed_area(r, y, water_level):
    """Area of the disk of radius ``r`` centred at height ``y`` below the water level [m2]."""
    return segment_area(r, water_level - (y - r))


@jit_inline
def buoyancy(area, rho_w_thickness, g):
    """Archimedes force on an immersed area (ρ_w t per unit area), vertical [N]."""
    return rho_w_thickness * g * area


@jit_inline
def fluid_gradient_force(area, rho_w_thickness, a_box):
    """Force of the horizontal pressure gradient of water moving with the box [N]."""
    return rho_w_thickness * area * a_box


@jit_inline
def wall_overlaps(x, y, r, width):
    """Overlaps of a disk with the floor, the left and the right wall [m] (> 0: contact)."""
    return r - y, r - x, x + r - width


@jit_inline
def body_forces_range(lo, hi, bodies, wall_history, physics, law, a_box):
    """Overwrite ``bodies.force`` and ``bodies.torque`` of bodies lo..hi-1 with their body and
    wall forces; returns (largest wall overlap / radius, floor normal force) of these bodies.

    With the velocities predicted at the full step (see :mod:`.forces`)."""
    vel, omg = bodies.predicted_velocity, bodies.predicted_angular_velocity
    pos, rad, mass, frc, trq = (
        bodies.position,
        bodies.radius,
        bodies.mass,
        bodies.force,
        bodies.torque,
    )
    p = physics
    g = p.g
    water = p.water
    buoy = p.rho_w * p.thickness
    worst = 0.0
    floor = 0.0
    for i in unsigned_range(lo, hi):  # no negative-index branch (see .contact.unsigned_range)
        x = pos[i, 0]
        y = pos[i, 1]
        vx = vel[i, 0]
        vy = vel[i, 1]
        r = rad[i]
        m = mass[i]
        fx = shaking_pseudo_force(m, a_box)
        fy = gravity(m, g)
        if water:
            area = immersed_area(r, y, p.water_level)
            if area > 0.0:
                fy += buoyancy(area, buoy, g)
                if p.gradient:
                    fx += fluid_gradient_force(area, buoy, a_box)
        wr = omg[i] * r
        t = 0.0
        overlaps = wall_overlaps(x, y, r, p.width)
        if p.periodic:  # no side walls
            overlaps = (overlaps[0], -1.0, -1.0)
        if overlaps[0] > 0.0 or overlaps[1] > 0.0 or overlaps[2] > 0.0:
            for w in range(3):
                cx, cy, ft, xi = wall_force(
                    WALL_NX[w], WALL_NY[w], overlaps[w], vx, vy, wr, wall_history[i, w], law
                )
                wall_history[i, w] = xi
                fx += cx
                fy += cy
                t += r * ft
                if w == FLOOR:
                    floor += cy
            worst = max(worst, max(overlaps[0], max(overlaps[1], overlaps[2])) / r)
        elif wall_history[i, 0] != 0.0 or wall_history[i, 1] != 0.0 or wall_history[i, 2] != 0.0:
            wall_history[i, 0] = 0.0  # the contact ended: forget its history (write only then)
            wall_history[i, 1] = 0.0
            wall_history[i, 2] = 0.0
        frc[i, 0] = fx
        frc[i, 1] = fy
        trq[i] = t
    return worst, floor


@jit_inline
def body_forces(bodies, wall_history, settings, a_box, diagnostics):
    """Overwrite ``bodies.force`` and ``bodies.torque`` with the body and wall forces.

    With the velocities predicted at the full step (see :mod:`.forces`). Writes the floor's normal
    force to ``diagnostics.floor_force``; returns the largest wall overlap / radius.
    """
    p = settings.physics
    law = contact_law(settings, p.mu_wall)
    n = bodies.mass.shape[0]
    worst, floor = body_forces_range(0, n, bodies, wall_history, p, law, a_box)
    diagnostics.floor_force[0] = floor
    return worst
