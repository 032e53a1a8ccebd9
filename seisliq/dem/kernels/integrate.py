"""Time stepping: velocity Verlet (kick--drift--kick) with the guards, and the step loop.

Forces are evaluated with velocities predicted at the full step (see :func:`kick_drift`); the
closing half kick of a step is fused with the opening half kick of the next one except where
the full-step velocities are needed (energy checks, the last step, a stop).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, jit_inline, jit_parallel, prange
from .contact import unsigned_range
from .fluid import fluid_advance
from .forces import compute_forces, compute_forces_parallel
from .neighbours import rebuild
from .status import GUARD_ENERGY, OK

#: steps between two kinetic-energy guard checks
KE_CHECK_EVERY = 256


@jit
def kinetic_energy(bodies):
    """Translational + rotational kinetic energy [J] (locked rotation counts zero)."""
    vel, omg, mass, inv_inertia = (
        bodies.velocity,
        bodies.angular_velocity,
        bodies.mass,
        bodies.inv_inertia,
    )
    e = 0.0
    for i in range(mass.shape[0]):
        e += 0.5 * mass[i] * (vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
        if inv_inertia[i] > 0.0:
            e += 0.5 * omg[i] * omg[i] / inv_inertia[i]
    return e


@jit
def kick(bodies, half_dt):
    """Half kick: v += (dt/2) F/m, ω += (dt/2) T/I."""
    vel, omg, frc, trq = bodies.velocity, bodies.angular_velocity, bodies.force, bodies.torque
    inv_mass, inv_inertia = bodies.inv_mass, bodies.inv_inertia
    for i in range(inv_mass.shape[0]):
        vel[i, 0] += half_dt * frc[i, 0] * inv_mass[i]
        vel[i, 1] += half_dt * frc[i, 1] * inv_mass[i]
        omg[i] += half_dt * trq[i] * inv_inertia[i]


@jit_inline
def _kick_drift_range(lo, hi, bodies, position_at_build, dt, rebuild_distance2, kick_dt):
    """:func:`kick_drift` of bodies lo..hi-1."""
    pos, vel, omg = bodies.position, bodies.velocity, bodies.angular_velocity
    frc, trq, inv_mass, inv_inertia = (
        bodies.force,
        bodies.torque,
        bodies.inv_mass,
        bodies.inv_inertia,
    )
    vpred, wpred = bodies.predicted_velocity, bodies.predicted_angular_velocity
    half = 0.5 * dt
    need = False
    for i in unsigned_range(lo, hi):  # no negative-index branch (see .contact.unsigned_range)
        ax = frc[i, 0] * inv_mass[i]
        ay = frc[i, 1] * inv_mass[i]
        aw = trq[i] * inv_inertia[i]
        vx = vel[i, 0] + kick_dt * ax
        vy = vel[i, 1] + kick_dt * ay
        w = omg[i] + kick_dt * aw
        vel[i, 0] = vx
        vel[i, 1] = vy
        omg[i] = w
        pos[i, 0] += dt * vx
        pos[i, 1] += dt * vy
        vpred[i, 0] = vx + half * ax
        vpred[i, 1] = vy + half * ay
        wpred[i] = w + half * aw
        ex = pos[i, 0] - position_at_build[i, 0]
        ey = pos[i, 1] - position_at_build[i, 1]
        if ex * ex + ey * ey > rebuild_distance2:
            need = True
    return need


@jit
def kick_drift(bodies, position_at_build, dt, rebuild_distance2, kick_dt):
    """Kick by ``kick_dt`` (dt/2 from full-step velocities, dt from half-step ones: the closing
    half kick of the previous step fused in) then drift; True when a body moved more than
    ``sqrt(rebuild_distance2)`` (half the skin) since the last neighbour-list build.

    Also predicts the full-step velocities ``v(t+dt/2) + (dt/2) F(t)/m`` (and spins) that the
    dashpots and tangential springs use: with the half-step velocity (LAMMPS) the damping lags
    by dt/2 and the restitution coefficient errs at first order in dt (-12 % for the paper's
    grain pair at dt = t_c/50); the prediction makes the error second order.
    """
    n = bodies.inv_mass.shape[0]
    return _kick_drift_range(0, n, bodies, position_at_build, dt, rebuild_distance2, kick_dt)


@jit
def _kick_drift_chunk(lo, hi, bodies, position_at_build, dt, rebuild_distance2, kick_dt):
    """:func:`_kick_drift_range` as a called function (a thread's chunk)."""
    return _kick_drift_range(lo, hi, bodies, position_at_build, dt, rebuild_distance2, kick_dt)


@jit_parallel
def kick_drift_parallel(bodies, position_at_build, dt, rebuild_distance2, kick_dt, nchunks):
    """:func:`kick_drift` over ``nchunks`` contiguous chunks of bodies, one numba thread each."""
    n = bodies.inv_mass.shape[0]
    per = (n + nchunks - 1) // nchunks
    need = np.zeros(nchunks, dtype=np.bool_)
    for c in prange(nchunks):
        lo = min(n, c * per)
        hi = min(n, (c + 1) * per)
        need[c] = _kick_drift_chunk(
            lo, hi, bodies, position_at_build, dt, rebuild_distance2, kick_dt
        )
    return need.any()


@jit
def energy_guard(bodies, settings, diagnostics):
    """Record the kinetic energy; GUARD_ENERGY when above the limit (or NaN), else OK."""
    e = kinetic_energy(bodies)
    diagnostics.kinetic_energy[0] = e
    if not e < settings.ke_limit:  # also catches NaN
        return GUARD_ENERGY
    return OK


@jit
def forces(bodies, neighbours, settings, diagnostics, buffers, t):
    """:func:`~.forces.compute_forces`, or its threaded form when there are thread buffers.

    ``buffers`` is None for a serial engine: numba then compiles this (and the step loop) for
    that type with the threaded branch pruned, so a serial run never compiles the parallel
    kernel (a cold compile of about 10 s instead of 19 s).
    """
    if buffers is None:
        return compute_forces(bodies, neighbours, settings, diagnostics, t)
    return compute_forces_parallel(bodies, neighbours, settings, diagnostics, buffers, t)


@jit
def advance(bodies, neighbours, settings, buffers, rebuild_distance2, kick_dt):
    """:func:`kick_drift`, or its threaded form when there are thread buffers."""
    dt = settings.dt
    built = neighbours.position_at_build
    if buffers is None:
        return kick_drift(bodies, built, dt, rebuild_distance2, kick_dt)
    return kick_drift_parallel(bodies, built, dt, rebuild_distance2, kick_dt, settings.threads)


@jit
def run_steps(bodies, neighbours, cells, settings, diagnostics, buffers, t0, nsteps):
    """Advance ``nsteps`` velocity-Verlet steps from time ``t0`` (forces at t0 already in
    ``bodies.force``); the pair forces over threads when ``buffers`` (else None) are given.

    Returns ``(steps_done, status)``. With NEED_CAPACITY the last step stopped after the drift:
    the caller grows the lists, rebuilds, evaluates the forces and kicks (the step's end).
    """
    dt = settings.dt
    lim = (0.5 * settings.skin) ** 2
    full = True  # velocities at a full step (else at the half step, kick pending)
    for s in range(nsteps):
        kick_dt = 0.5 * dt if full else dt
        if advance(bodies, neighbours, settings, buffers, lim, kick_dt):
            st = rebuild(bodies, neighbours, cells, settings)
            if st != OK:
                return s, st
        st = forces(bodies, neighbours, settings, diagnostics, buffers, t0 + (s + 1) * dt)
        if st == OK:  # the pore water's part of the step (nothing without a fluid)
            st = fluid_advance(bodies, bodies.fluid, settings, t0 + (s + 1) * dt)
        check = (s + 1) % KE_CHECK_EVERY == 0 or s + 1 == nsteps
        full = check or st != OK
        if full:
            kick(bodies, 0.5 * dt)
        if st != OK:
            return s + 1, st
        if check:
            st = energy_guard(bodies, settings, diagnostics)
            if st != OK:
                return s + 1, st
    return nsteps, OK
