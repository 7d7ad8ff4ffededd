"""Forward kinematics: local joint rotations to world rotations and positions.

Convention: ``T_world_joint = T_world_parent · [R_local | t]`` with ``t`` the joint's offset (or
its translation when given); column vectors; wxyz quaternions. Leading dimensions batch.
"""

from __future__ import annotations

import functools
import math
import os
from typing import TYPE_CHECKING

import numpy as np

from ._kernels import fk as _fk
from .errors import ShapeError

if TYPE_CHECKING:  # the skeleton imports this module (FK of its rest pose): no circle
    from .skeleton import Skeleton


def _float_array(x, name: str, dtype=None) -> np.ndarray:
    a = np.asarray(x) if dtype is None else np.asarray(x, dtype=dtype)
    if a.dtype != np.float64 and a.dtype != np.float32:
        if a.dtype.kind not in "biuf":
            raise ShapeError(f"{name}: expected a numeric array, got dtype {a.dtype}")
        a = a.astype(np.float64)
    return a


_F64 = np.dtype(np.float64)


def forward_kinematics(skeleton: Skeleton, rotations, root_positions, translations=None, *,
                       out=None, threads: int | None = None):
    """World rotations and positions of every joint.

    rotations: ``(..., J, 4)`` local wxyz rotations (unit).
    root_positions: ``(..., 3)`` world position of the root joint (broadcasts).
    translations: ``(..., J, 3)`` local translations that replace the offsets, or ``None``.
    out: optional ``(world_rotations, world_positions)`` C-contiguous arrays of the result's
        shape and dtype to write into (saves the allocation when called in a loop).
    threads: split a large batch over up to this many threads (the calling one and a shared
        pool; the same bits as one thread); ``None``: one.
    Returns ``(world_rotations (..., J, 4), world_positions (..., J, 3))`` in the dtype of
    ``rotations`` (float64 unless float32 is given).
    """
    J = skeleton.parents.shape[0]
    # Fast path for the interactive case: one float64 pose, no translations.
    if (
        out is None
        and translations is None
        and type(rotations) is np.ndarray
        and type(root_positions) is np.ndarray
        and rotations.shape == (J, 4)
        and root_positions.shape == (3,)
        and rotations.dtype == _F64
        and root_positions.dtype == _F64
        and rotations.flags.c_contiguous
    ):
        out_r = np.empty((J, 4))
        out_p = np.empty((J, 3))
        _fk.fk_single(skeleton.parents, skeleton.offsets, rotations, root_positions, out_r, out_p)
        return out_r, out_p
    batch, args = _batch_args(skeleton, rotations, root_positions, translations)
    dtype = args[2].dtype
    n = args[2].shape[0]
    if out is None:
        out_r = np.empty((n, J, 4), dtype)
        out_p = np.empty((n, J, 3), dtype)
    else:
        out_r, out_p = (_check_out(o, (*batch, J, k), dtype, name).reshape(n, J, k)
                        for o, k, name in zip(out, (4, 3), ("out[0]", "out[1]"), strict=True))
    _run(_fk.fk_batch, args, (out_r, out_p), _threads(threads, n))
    return out_r.reshape(*batch, J, 4), out_p.reshape(*batch, J, 3)


def forward_positions(skeleton: Skeleton, rotations, root_positions, translations=None, *,
                      out=None, threads: int | None = None) -> np.ndarray:
    """World positions ``(..., J, 3)`` of every joint: ``forward_kinematics(...)[1]``, faster
    (the world rotations are never written out, those of joints without children never
    computed, and multiplies and adds fused where the CPU can: equal to it up to rounding,
    ~1e-15 of the coordinates' size, not bit for bit). Arguments as ``forward_kinematics``;
    ``out`` one ``(..., J, 3)`` array."""
    J = skeleton.parents.shape[0]
    batch, args = _batch_args(skeleton, rotations, root_positions, translations)
    n = args[2].shape[0]
    if out is None:
        out_p = np.empty((n, J, 3), args[2].dtype)
    else:
        out_p = _check_out(out, (*batch, J, 3), args[2].dtype, "out").reshape(n, J, 3)
    _run(_fk.positions_batch, args, (out_p,), _threads(threads, n))
    return out_p.reshape(*batch, J, 3)


#: poses per task at least, when a batch is split over threads
_MIN_TASK = 512
#: tasks per thread: the threads take the next task until none is left, so a thread that the
#: machine's other work slows down takes fewer
_TASKS_PER_THREAD = 4


def _threads(threads, n: int) -> int:
    """Threads for a batch of ``n`` poses: ``threads`` (None or 1: one), at most the CPUs and
    one per ``_MIN_TASK`` poses."""
    if threads is None:
        return 1
    if not isinstance(threads, int) or isinstance(threads, bool) or threads < 1:
        raise ShapeError(f"threads: expected a positive whole number, got {threads!r}")
    return max(1, min(threads, os.cpu_count() or 1, n // _MIN_TASK))


def _run(kernel, args, outs, threads: int) -> None:
    """``kernel(*args, *outs)`` over the batch (axis 0 of ``args[2:5]`` and ``outs``), split in
    tasks over ``threads`` threads: the calling one and ``threads - 1`` of a shared pool. The
    kernels release the GIL and compute each pose alone: the same bits however it is split."""
    if threads == 1:
        kernel(*args, *outs)
        return
    parents, offsets, rot, root, trans, use_t = args
    n = rot.shape[0]
    size = max(_MIN_TASK, -(-n // (threads * _TASKS_PER_THREAD)))
    tasks = iter(range(0, n, size))  # next() on it is atomic under the GIL

    def work():
        for a in tasks:
            b = a + size
            kernel(parents, offsets, rot[a:b], root[a:b], trans[a:b] if use_t else trans, use_t,
                   *(o[a:b] for o in outs))

    helpers = [_pool().submit(work) for _ in range(threads - 1)]
    work()
    for h in helpers:
        h.result()


@functools.cache
def _pool():
    from concurrent.futures import ThreadPoolExecutor

    return ThreadPoolExecutor(max(1, (os.cpu_count() or 1) - 1), "manikin-fk")


def _batch_args(skeleton: Skeleton, rotations, root_positions, translations):
    """``(batch shape, (parents, offsets, rotations (n, J, 4), roots (n, 3), translations,
    use_translations))`` checked and flattened for the batch kernels."""
    J = skeleton.parents.shape[0]
    rot = _float_array(rotations, "rotations")
    if rot.ndim < 2 or rot.shape[-2:] != (J, 4):
        raise ShapeError(f"rotations: expected (..., {J}, 4), got {rot.shape}")
    dtype = rot.dtype
    batch = rot.shape[:-2]
    root = _float_array(root_positions, "root_positions", dtype)
    if root.ndim < 1 or root.shape[-1] != 3:
        raise ShapeError(f"root_positions: expected (..., 3), got {root.shape}")
    if root.shape[:-1] != batch:
        try:
            root = np.broadcast_to(root, (*batch, 3))
        except ValueError:
            raise ShapeError(
                f"root_positions: expected (..., 3) with leading shape {batch}, got {root.shape}"
            ) from None
    n = math.prod(batch)
    rot_flat = np.ascontiguousarray(rot.reshape(n, J, 4))
    root_flat = np.ascontiguousarray(root.reshape(n, 3))
    if translations is None:
        trans_flat = _fk.empty_translations(dtype)
        use_t = False
    else:
        tr = _float_array(translations, "translations", dtype)
        if tr.ndim < 2 or tr.shape[-2:] != (J, 3):
            raise ShapeError(f"translations: expected (..., {J}, 3), got {tr.shape}")
        if tr.shape[:-2] != batch:
            try:
                tr = np.broadcast_to(tr, (*batch, J, 3))
            except ValueError:
                raise ShapeError(f"translations: expected leading shape {batch}, "
                                 f"got {tr.shape}") from None
        trans_flat = np.ascontiguousarray(tr.reshape(n, J, 3))
        use_t = True
    offsets = skeleton.offsets if dtype == _F64 else skeleton.offsets.astype(dtype)
    return batch, (skeleton.parents, offsets, rot_flat, root_flat, trans_flat, use_t)


class FKModel(functools.partial):
    """Forward kinematics prepared for one skeleton, with reused output buffers (as
    pinocchio's ``Model`` / ``Data`` pair): the cheapest call for one pose at a time.

    ``model(rotations (J, 4), root_position (3,))`` computes one pose into ``model.world
    (J, 7)`` (world wxyz, then xyz, per joint), read through the views ``model.world_rotations
    (J, 4)`` and ``model.world_positions (J, 3)``; like pinocchio's ``forwardKinematics`` it
    returns ``None`` and the next call overwrites the views (copy them to keep them). The same
    bits as ``forward_kinematics``; no translations. The call is one compiled function bound to
    the model's buffer, with no Python in between: it takes float64 arrays of those dimensions
    (any layout, read-only too) and raises ``ShapeError`` (nothing written) for anything else:
    other lengths, lists, float32 or integer arrays, other dimensions (convert with
    ``np.asarray(x, np.float64)``).
    """

    def __new__(cls, skeleton: Skeleton):
        J = skeleton.parents.shape[0]
        buffer = np.zeros((J, _fk.PREPARED_COLUMNS))
        buffer[:, 7:10] = skeleton.offsets
        buffer[:, 10] = skeleton.parents
        self = super().__new__(cls, _prepared_kernel(), buffer)
        self.skeleton = skeleton
        self.world = buffer[:, :7]
        self.world_rotations = buffer[:, :4]
        self.world_positions = buffer[:, 4:7]
        self(np.array(skeleton.rest_rotations, order="C"), skeleton.offsets[0].copy())
        return self

    def __repr__(self) -> str:
        return f"FKModel({len(self.skeleton.names)} joints)"

    def __reduce__(self):  # pickle / copy: a new model of the same skeleton
        return type(self), (self.skeleton,)


@functools.cache
def _prepared_kernel():
    """``_fk.fk_prepared`` compiled (or loaded from numba's cache) for its one signature,
    compiling disabled: a call with other types raises ``TypeError`` instead of compiling."""
    kernel = _fk.fk_prepared
    kernel.compile(_fk.PREPARED_SIGNATURE)
    kernel.disable_compile()
    kernel._explain_matching_error = _refuse_types  # numba's dispatcher calls it on no match
    return kernel


def _refuse_types(_buffer, *args, **_kws):
    """Why ``FKModel`` refused its arguments, as a ``ShapeError`` (instead of numba's
    "No matching definition for argument type(s) ..."); only called on that error path."""
    def described(a):
        return f"{a.ndim}-D {a.dtype} array" if isinstance(a, np.ndarray) else type(a).__name__

    got = ", ".join(f"{name} {described(a)}" for name, a in
                    zip(("rotations", "root_position"), args, strict=False))
    raise ShapeError(f"FKModel: expected float64 arrays rotations (J, 4) and root_position (3,), "
                     f"got {got} (convert with np.asarray(x, np.float64))")


def _check_out(a, shape, dtype, name) -> np.ndarray:
    if not isinstance(a, np.ndarray) or a.shape != shape or a.dtype != dtype or not (
        a.flags.c_contiguous and a.flags.writeable
    ):
        got = f"{a.shape} {a.dtype}" if isinstance(a, np.ndarray) else type(a).__name__
        raise ShapeError(f"{name}: expected a writeable C-contiguous {shape} {dtype} array, "
                         f"got {got}")
    return a


def end_site_positions(skeleton: Skeleton, world_rotations, world_positions) -> np.ndarray:
    """World positions ``(..., E, 3)`` of the skeleton's end sites, from an FK result."""
    wr = _float_array(world_rotations, "world_rotations")
    wp = _float_array(world_positions, "world_positions", wr.dtype)
    J = skeleton.parents.shape[0]
    if wr.shape[-2:] != (J, 4) or wp.shape[-2:] != (J, 3) or wr.shape[:-2] != wp.shape[:-2]:
        raise ShapeError(f"expected (..., {J}, 4) and (..., {J}, 3), got {wr.shape} and {wp.shape}")
    batch = wr.shape[:-2]
    n = math.prod(batch)
    E = len(skeleton.end_site_names)
    out = np.empty((n, E, 3), wr.dtype)
    offsets = skeleton.end_site_offsets.astype(wr.dtype, copy=False)
    _fk.points_on_joints(skeleton.end_site_parents, offsets,
                         np.ascontiguousarray(wr.reshape(n, J, 4)),
                         np.ascontiguousarray(wp.reshape(n, J, 3)), out)
    return out.reshape(*batch, E, 3)


def world_matrices(world_rotations, world_positions) -> np.ndarray:
    """Homogeneous transforms ``T_world_joint (..., 4, 4)`` from FK rotations and positions."""
    from .rotations.matrix import matrix_from_quat

    wr = _float_array(world_rotations, "world_rotations")
    wp = _float_array(world_positions, "world_positions", wr.dtype)
    out = np.zeros((*wr.shape[:-1], 4, 4), wr.dtype)
    out[..., :3, :3] = matrix_from_quat(wr)
    out[..., :3, 3] = wp
    out[..., 3, 3] = 1.0
    return out
