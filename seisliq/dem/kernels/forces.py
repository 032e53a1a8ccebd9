"""All forces of a step: body forces, then the grain pairs, then the intruder's contacts.

The dashpots and tangential springs use the velocities predicted at the full step
(``bodies.predicted_velocity``, ``predicted_angular_velocity``; see
:func:`.integrate.kick_drift`); the engine copies the current velocities there to evaluate
the forces of a state outside a step.

The pieces are inlined into :func:`compute_forces` and :func:`compute_forces_parallel` (numba
IR inlining): a call per piece would pass, and reference-count, every array of the containers
(measured: 3-4 % of a step of a 5 600-grain bed).

:func:`compute_forces` runs the grain pairs in one thread; :func:`compute_forces_parallel`
splits the grains into ``settings.threads`` contiguous chunks, one numba thread each: a chunk
writes its grains' forces in place and spills only the reactions on later chunks' grains
(few: the grains are numbered along the cells) into its own buffer, added in chunk order (the
result depends on the thread count, not on thread timing).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, jit_inline, jit_parallel, prange
from .body_forces import body_forces, body_forces_range, shaking_acceleration
from .contact import ONE, contact_law, disk_pair, nearest_image, unsigned_range
from .fluid import fluid_forces
from .status import GUARD_OVERLAP, OK


@jit_inline
def grain_pairs(lo, hi, bodies, pairs, law, force, torque, split, spill, spill_t):
    """Grain-grain contacts of grains lo..hi-1 (half list); adds into ``force``, ``torque``,
    but the reactions on grains j >= ``split`` into ``spill``, ``spill_t`` (a thread's chunk:
    the grains of the later chunks are not its to write).

    Returns the largest overlap / smaller radius of these contacts.
    """
    vel, omg = bodies.predicted_velocity, bodies.predicted_angular_velocity
    pos, rad = bodies.position, bodies.radius
    start, partner, history = pairs.start, pairs.partner, pairs.history
    worst = 0.0
    # unsigned indices (see :func:`.contact.unsigned_range`): no negative-index wraparound
    for i in unsigned_range(lo, hi):
        xi_ = pos[i, 0]
        yi = pos[i, 1]
        vxi = vel[i, 0]
        vyi = vel[i, 1]
        ri = rad[i]
        wri = omg[i] * ri
        fxi = 0.0
        fyi = 0.0
        ti = 0.0
        for k in unsigned_range(start[i], start[i + ONE]):
            j = np.uint64(partner[k])
            rj = rad[j]
            dx, dy = nearest_image(pos[j, 0] - xi_, law.period), pos[j, 1] - yi
            dvx, dvy = vel[j, 0] - vxi, vel[j, 1] - vyi
            wr = wri + omg[j] * rj
            touch, fx, fy, ft, h, w = disk_pair(dx, dy, ri, rj, dvx, dvy, wr, history[k], law)
            history[k] = h
            if touch:
                fxi += fx
                fyi += fy
                ti += ri * ft
                if j < np.uint64(split):
                    force[j, 0] -= fx
                    force[j, 1] -= fy
                    torque[j] += rj * ft
                else:
                    spill[j, 0] -= fx
                    spill[j, 1] -= fy
                    spill_t[j] += rj * ft
                rmin = min(ri, rj)
                if w > worst * rmin:  # overlap / smaller radius, divided only on a new max
                    worst = w / rmin
        force[i, 0] += fxi
        force[i, 1] += fyi
        torque[i] += ti
    return worst


@jit_inline
def intruder_pairs(bodies, b, pairs, law):
    """Contacts of the intruder (body ``b``) with the grains of its list; adds the forces."""
    vel, omg = bodies.predicted_velocity, bodies.predicted_angular_velocity
    pos, rad, frc, trq = bodies.position, bodies.radius, bodies.force, bodies.torque
    partner, history = pairs.intruder_partner, pairs.intruder_history
    worst = 0.0
    xb = pos[b, 0]
    yb = pos[b, 1]
    rb = rad[b]
    wrb = omg[b] * rb
    for k in unsigned_range(0, pairs.intruder_count[0]):
        j = np.uint64(partner[k])
        rj = rad[j]
        dx, dy = nearest_image(pos[j, 0] - xb, law.period), pos[j, 1] - yb
        dvx, dvy = vel[j, 0] - vel[b, 0], vel[j, 1] - vel[b, 1]
        wr = wrb + omg[j] * rj
        touch, fx, fy, ft, h, w = disk_pair(dx, dy, rb, rj, dvx, dvy, wr, history[k], law)
        history[k] = h
        if touch:
            frc[b, 0] += fx
            frc[b, 1] += fy
            trq[b] += rb * ft
            frc[j, 0] -= fx
            frc[j, 1] -= fy
            trq[j] += rj * ft
            worst = max(worst, w / min(rb, rj))
    return worst


@jit_inline
def _finish(bodies, neighbours, settings, diagnostics, worst):
    """Add the intruder's contacts, record the diagnostics, apply the overlap guard."""
    ng = settings.n_grains
    if bodies.mass.shape[0] > ng:
        law = contact_law(settings, settings.physics.mu)
        worst = max(worst, intruder_pairs(bodies, ng, neighbours.pairs, law))
    diagnostics.max_overlap[0] = max(diagnostics.max_overlap[0], worst)
    diagnostics.floor_force_sum[0] += diagnostics.floor_force[0]
    diagnostics.floor_force_samples[0] += 1
    if worst > settings.physics.max_overlap:
        return GUARD_OVERLAP
    return OK


@jit
def compute_forces(bodies, neighbours, settings, diagnostics, t):
    """All forces and torques at time ``t``; returns OK or GUARD_OVERLAP."""
    p = settings.physics
    a_box = shaking_acceleration(t, p.a0, p.omega, p.ramp)
    worst = body_forces(bodies, neighbours.wall_history, settings, a_box, diagnostics)
    law = contact_law(settings, p.mu)
    ng = settings.n_grains
    frc, trq = bodies.force, bodies.torque
    w = grain_pairs(0, ng, bodies, neighbours.pairs, law, frc, trq, ng, frc, trq)
    fluid_forces(bodies, bodies.fluid)  # the pore water's drag (nothing without a fluid)
    return _finish(bodies, neighbours, settings, diagnostics, max(worst, w))


@jit
def _grain_pairs_chunk(lo, hi, bodies, wall_history, pairs, physics, law, wall_law, a_box, fb, tb):
    """The work of one thread: the body and wall forces of grains lo..hi-1 (written in place),
    then their pairs (:func:`grain_pairs`), the reactions on later chunks' grains into this
    chunk's spill buffer ``fb``, ``tb``, whose rows hi..reach (reach: the largest partner of
    these grains) it zeroes first. A called function: the prange body stays small.

    Returns (largest overlap ratio, floor normal force, reach).
    """
    start, partner = pairs.start, pairs.partner
    reach = hi - 1
    for k in unsigned_range(start[lo], start[hi]):
        reach = max(reach, partner[k])
    for j in unsigned_range(hi, reach + 1):
        fb[j, 0] = 0.0
        fb[j, 1] = 0.0
        tb[j] = 0.0
    worst, floor = body_forces_range(lo, hi, bodies, wall_history, physics, wall_law, a_box)
    w = grain_pairs(lo, hi, bodies, pairs, law, bodies.force, bodies.torque, hi, fb, tb)
    return max(worst, w), floor, reach


@jit_parallel
def _grain_pairs_threaded(
    bodies, wall_history, pairs, physics, law, wall_law, a_box, buffers, n_grains, nchunks
):
    """Body forces and pairs of ``nchunks`` contiguous chunks of grains, one numba thread
    each (:func:`_grain_pairs_chunk`). Returns per chunk the largest overlap ratio, the floor
    force and the last grain its spill buffer reaches.

    (A separate function: the containers reach the threads as arguments; numba's ``prange``
    cannot take a tuple unpacked from another tuple inside the same function.)
    """
    fbuf = buffers.force
    tbuf = buffers.torque
    wchunk = np.zeros(nchunks)
    fchunk = np.zeros(nchunks)
    reach = np.zeros(nchunks, dtype=np.int64)
    per = (n_grains + nchunks - 1) // nchunks
    for c in prange(nchunks):
        lo = min(n_grains, c * per)
        hi = min(n_grains, (c + 1) * per)
        w, f, r = _grain_pairs_chunk(
            lo, hi, bodies, wall_history, pairs, physics, law, wall_law, a_box, fbuf[c], tbuf[c]
        )
        wchunk[c] = w
        fchunk[c] = f
        reach[c] = r
    return wchunk, fchunk, reach


@jit
def compute_forces_parallel(bodies, neighbours, settings, diagnostics, buffers, t):
    """:func:`compute_forces` with the grains split into ``settings.threads`` contiguous
    chunks, one numba thread each, without atomics and without full-size buffers to clear
    and sum: a chunk writes its own grains' body, wall and pair forces in place and the
    reactions on later chunks' grains (those within reach of its last grains: the grains are
    numbered along the cells) into its spill buffer (``buffers.force[c]``, ``.torque[c]``),
    added after the threads join, in chunk order. The result depends on the thread count
    (summation order), not on thread timing; it equals the serial one to rounding.
    """
    p = settings.physics
    a_box = shaking_acceleration(t, p.a0, p.omega, p.ramp)
    law = contact_law(settings, p.mu)
    wall_law = contact_law(settings, p.mu_wall)
    n_grains = settings.n_grains
    nchunks = settings.threads
    wall_history = neighbours.wall_history
    wchunk, fchunk, reach = _grain_pairs_threaded(
        bodies, wall_history, neighbours.pairs, p, law, wall_law, a_box, buffers, n_grains,
        nchunks,
    )  # fmt: skip
    # the intruder's body and wall forces (it is no grain of a chunk)
    n = bodies.mass.shape[0]
    worst, floor = body_forces_range(n_grains, n, bodies, wall_history, p, wall_law, a_box)
    fbuf = buffers.force
    tbuf = buffers.torque
    frc = bodies.force
    trq = bodies.torque
    per = (n_grains + nchunks - 1) // nchunks
    for c in range(nchunks):
        worst = max(worst, wchunk[c])
        floor += fchunk[c]
        for j in range(min(n_grains, (c + 1) * per), reach[c] + 1):
            frc[j, 0] += fbuf[c, j, 0]
            frc[j, 1] += fbuf[c, j, 1]
            trq[j] += tbuf[c, j]
    diagnostics.floor_force[0] = floor
    fluid_forces(bodies, bodies.fluid)  # the pore water's drag (nothing without a fluid)
    return _finish(bodies, neighbours, settings, diagnostics, worst)
