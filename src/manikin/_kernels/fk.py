"""Forward-kinematics kernels: one pose ``(J, ...)`` and flat batches ``(N, J, ...)`` (split over
threads by ``kinematics._run``: each pose computed alone, the GIL released)."""

from __future__ import annotations

import numba as nb
import numpy as np

from ..errors import ShapeError
from .quat import q_mul, q_rotate


@nb.njit(cache=True, nogil=True, inline="always")
def _rotate_add(out, j, base, k, aw, ax, ay, az, vx, vy, vz):  # pragma: no cover - compiled
    """``out[j] = base[k] + q v`` for unit ``q = (aw, ax, ay, az)``."""
    r = q_rotate(aw, ax, ay, az, vx, vy, vz)
    out[j, 0] = base[k, 0] + r[0]
    out[j, 1] = base[k, 1] + r[1]
    out[j, 2] = base[k, 2] + r[2]


@nb.njit(cache=True, nogil=True, inline="always")
def _fk_pose(parents, offsets, rotations, root_position, out_rotations,
             out_positions):  # pragma: no cover - compiled
    """One pose; ``offsets`` (J, 3) are the skeleton's offsets or the pose's translations."""
    for c in range(4):
        out_rotations[0, c] = rotations[0, c]
    for c in range(3):
        out_positions[0, c] = root_position[c]
    for j in range(1, rotations.shape[0]):
        p = parents[j]
        aw = out_rotations[p, 0]
        ax = out_rotations[p, 1]
        ay = out_rotations[p, 2]
        az = out_rotations[p, 3]
        r = q_mul(aw, ax, ay, az, rotations[j, 0], rotations[j, 1], rotations[j, 2],
                  rotations[j, 3])
        out_rotations[j, 0] = r[0]
        out_rotations[j, 1] = r[1]
        out_rotations[j, 2] = r[2]
        out_rotations[j, 3] = r[3]
        _rotate_add(out_positions, j, out_positions, p, aw, ax, ay, az,
                    offsets[j, 0], offsets[j, 1], offsets[j, 2])


@nb.njit(cache=True, nogil=True)
def fk_single(parents, offsets, rotations, root_position, out_rotations,
              out_positions):  # pragma: no cover - compiled
    """One pose: rotations (J, 4), root_position (3,), outputs (J, 4) and (J, 3)."""
    _fk_pose(parents, offsets, rotations, root_position, out_rotations, out_positions)


@nb.njit(cache=True, nogil=True)
def fk_batch(parents, offsets, rotations, root_positions, translations, use_translations,
             out_rotations, out_positions):  # pragma: no cover - compiled
    """World rotations/positions for ``N`` poses of one tree (joints parents-first).

    parents (J,) int64; offsets (J, 3); rotations (N, J, 4) wxyz local; root_positions (N, 3);
    translations (N, J, 3) used instead of offsets when ``use_translations``;
    out_rotations (N, J, 4); out_positions (N, J, 3).
    """
    for n in range(rotations.shape[0]):
        local = translations[n] if use_translations else offsets
        _fk_pose(parents, local, rotations[n], root_positions[n], out_rotations[n],
                 out_positions[n])


@nb.njit(cache=True, nogil=True)
def points_on_joints(parents_of_points, offsets_of_points, world_rotations, world_positions,
                     out):  # pragma: no cover - compiled
    """World positions ``(N, E, 3)`` of points fixed to joints (end sites)."""
    for n in range(world_rotations.shape[0]):
        for e in range(parents_of_points.shape[0]):
            p = parents_of_points[e]
            _rotate_add(out[n], e, world_positions[n], p, world_rotations[n, p, 0],
                        world_rotations[n, p, 1], world_rotations[n, p, 2],
                        world_rotations[n, p, 3], offsets_of_points[e, 0],
                        offsets_of_points[e, 1], offsets_of_points[e, 2])


_NO_TRANSLATIONS = {np.dtype(np.float64): np.zeros((1, 1, 3)),
                    np.dtype(np.float32): np.zeros((1, 1, 3), np.float32)}


def empty_translations(dtype) -> np.ndarray:
    """A placeholder for ``translations`` when a call has none (never read)."""
    return _NO_TRANSLATIONS[np.dtype(dtype)]


# ---- prepared models and the positions-only path --------------------------------------------

#: Columns of a prepared model's buffer ``(J, 11)``: world wxyz, world xyz, offset xyz, parent.
PREPARED_COLUMNS = 11

#: The one signature ``fk_prepared`` is compiled for (``FKModel`` then disables compiling): the
#: buffer, then any float64 arrays (J, 4) and (3,) (every layout, writeable or not, converts to
#: these read-only ones without a copy). One signature: numba's dispatch with two or more costs
#: ~0.1-0.2 µs more a call, about the computation of the 17-DOF chain.
PREPARED_SIGNATURE = nb.void(nb.types.Array(nb.float64, 2, "C"),
                             nb.types.Array(nb.float64, 2, "A", readonly=True),
                             nb.types.Array(nb.float64, 1, "A", readonly=True))


# ``_nrt=False``: the kernel allocates nothing, so its arguments are unboxed without numba's
# reference-counted wrappers (one allocation per array argument saved, ~0.2 µs a call); the GIL
# is kept: releasing and taking it back costs more (~0.3 µs) than this kernel's work. Three
# arguments, nothing returned: each further array costs ~0.06 µs of dispatch and unboxing, half
# the computation of the 17-DOF chain (~0.12 µs).
@nb.njit(cache=True, _nrt=False)
def fk_prepared(model, rotations, root_position):  # pragma: no cover - compiled
    """One pose into the prepared buffer ``model (J, 11)`` (world wxyz, world xyz, then the
    joint's offset and parent index (as a float), read only). ``rotations (J, 4)``,
    ``root_position (3,)``; raises ``ShapeError`` (nothing written) when a shape does not
    match."""
    J = model.shape[0]
    if rotations.shape[0] != J or rotations.shape[1] != 4 or root_position.shape[0] != 3:
        raise ShapeError("FKModel: expected rotations (J, 4) for the model's J joints and "
                         "root_position (3,)")
    bw, bx, by, bz = rotations[0, 0], rotations[0, 1], rotations[0, 2], rotations[0, 3]
    px, py, pz = root_position[0], root_position[1], root_position[2]
    model[0, 0], model[0, 1], model[0, 2], model[0, 3] = bw, bx, by, bz
    model[0, 4], model[0, 5], model[0, 6] = px, py, pz
    for j in range(1, J):
        p = int(model[j, 10])
        # along a chain the parent's pose is still in registers: no store-to-load wait on the
        # critical path (~25 % faster on a serial chain; the same arithmetic, the same bits)
        if p == j - 1:
            aw, ax, ay, az = bw, bx, by, bz
            ox, oy, oz = px, py, pz
        else:
            aw, ax, ay, az = model[p, 0], model[p, 1], model[p, 2], model[p, 3]
            ox, oy, oz = model[p, 4], model[p, 5], model[p, 6]
        bw, bx, by, bz = q_mul(aw, ax, ay, az, rotations[j, 0], rotations[j, 1],
                               rotations[j, 2], rotations[j, 3])
        v = q_rotate(aw, ax, ay, az, model[j, 7], model[j, 8], model[j, 9])
        px = ox + v[0]
        py = oy + v[1]
        pz = oz + v[2]
        model[j, 0], model[j, 1], model[j, 2], model[j, 3] = bw, bx, by, bz
        model[j, 4], model[j, 5], model[j, 6] = px, py, pz


@nb.njit(cache=True, nogil=True, inline="always")
def _positions_pose(parents, has_children, offsets, rotations, root_position, world,
                    out_positions):  # pragma: no cover - compiled
    """One pose's world positions, each as ``_fk_pose`` computes it (fused as the caller's
    ``fastmath`` allows), the work whose result is not needed left out: a joint without
    children needs no world rotation, and a joint at a zero offset sits at its parent's
    position (``+ q 0`` adds zeros). ``world (J, 4)`` scratch."""
    bw, bx, by, bz = rotations[0, 0], rotations[0, 1], rotations[0, 2], rotations[0, 3]
    px, py, pz = root_position[0], root_position[1], root_position[2]
    world[0, 0], world[0, 1], world[0, 2], world[0, 3] = bw, bx, by, bz
    out_positions[0, 0], out_positions[0, 1], out_positions[0, 2] = px, py, pz
    for j in range(1, rotations.shape[0]):
        p = parents[j]
        if p == j - 1:  # the parent's pose still in registers, as in ``fk_prepared``
            aw, ax, ay, az = bw, bx, by, bz
            ox, oy, oz = px, py, pz
        else:
            aw, ax, ay, az = world[p, 0], world[p, 1], world[p, 2], world[p, 3]
            ox, oy, oz = out_positions[p, 0], out_positions[p, 1], out_positions[p, 2]
        if has_children[j]:
            bw, bx, by, bz = q_mul(aw, ax, ay, az, rotations[j, 0], rotations[j, 1],
                                   rotations[j, 2], rotations[j, 3])
            world[j, 0], world[j, 1], world[j, 2], world[j, 3] = bw, bx, by, bz
        vx = offsets[j, 0]
        vy = offsets[j, 1]
        vz = offsets[j, 2]
        if vx == 0.0 and vy == 0.0 and vz == 0.0:
            px, py, pz = ox, oy, oz
        else:
            v = q_rotate(aw, ax, ay, az, vx, vy, vz)
            px = ox + v[0]
            py = oy + v[1]
            pz = oz + v[2]
        out_positions[j, 0], out_positions[j, 1], out_positions[j, 2] = px, py, pz


@nb.njit(cache=True, nogil=True)
def _has_children(parents):  # pragma: no cover - compiled
    """``(J,)`` bool: the joints that are some joint's parent."""
    out = np.zeros(parents.shape[0], np.bool_)
    for j in range(1, parents.shape[0]):
        out[parents[j]] = True
    return out


#: The positions-only loop lets LLVM fuse ``a * b + c`` into one rounding (FMA where the CPU has
#: it): ~1.25x faster here, the result within rounding of ``fk_batch``'s instead of the same
#: bits (each pose is computed alone, so however a batch is split the bits are the same).
POSITIONS_FASTMATH = {"contract"}


@nb.njit(cache=True, nogil=True, fastmath=POSITIONS_FASTMATH)
def positions_batch(parents, offsets, rotations, root_positions, translations,
                    use_translations, out_positions):  # pragma: no cover - compiled
    """World positions ``(N, J, 3)`` only, as ``fk_batch`` computes them up to fused roundings
    (``_positions_pose``: the world rotations left in one small scratch ``(J, 4)``, unused ones
    not computed)."""
    world = np.empty((rotations.shape[1], 4), rotations.dtype)
    has_children = _has_children(parents)
    for n in range(rotations.shape[0]):
        local = translations[n] if use_translations else offsets
        _positions_pose(parents, has_children, local, rotations[n], root_positions[n], world,
                        out_positions[n])
