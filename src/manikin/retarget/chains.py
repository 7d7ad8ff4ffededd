"""Joint chains of the target posed so that a body takes a wanted world rotation.

A ``Chain`` is the run of target joints from a body ``A`` whose world rotation is known down to
a body ``B`` that must take the world rotation ``W*`` (one per frame): one joint (an H-Anim
shoulder, a hinge knee), or several (a robot hip: yaw, roll and pitch hinges). ``solve_chain``
finds the joint angles of every frame at once (numpy over frames): an exact decomposition when
one joint can take the whole rotation, then damped Gauss-Newton on the angles, clipped to the
joint limits after each step, with the residual weighting the body's bone direction above its
twist, so that a joint short of a degree of freedom (a hinge, a universal ankle) or held by a
limit still points the bone where it must.

Angles are the skeleton's own joint coordinates: ``local = rest · exp(θ₁a₁) exp(θ₂a₂) ...``
about the joint's axes in order (the same as ``manikin.constraints`` for Euler-box joints).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rotations import euler_from_quat, quat_apply, quat_conjugate, quat_multiply

_LETTERS = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}


def quat_between(a, b) -> np.ndarray:
    """Shortest-arc rotations ``(..., 4)`` taking directions ``a`` to ``b`` ``(..., 3)``."""
    a = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-300)
    b = b / np.maximum(np.linalg.norm(b, axis=-1, keepdims=True), 1e-300)
    a, b = np.broadcast_arrays(a, b)
    w = 1.0 + np.sum(a * b, axis=-1, keepdims=True)
    xyz = np.cross(a, b)
    anti = w[..., 0] < 1e-9  # opposite: any perpendicular axis, half-turn
    if np.any(anti):
        perp = np.cross(a[anti], np.array([1.0, 0.0, 0.0]))
        small = np.linalg.norm(perp, axis=-1) < 1e-6
        perp[small] = np.cross(a[anti][small], np.array([0.0, 1.0, 0.0]))
        xyz = xyz.copy()
        w = w.copy()
        xyz[anti] = perp
        w[anti] = 0.0
    q = np.concatenate([w, xyz], axis=-1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_exp_axis(axis, angle) -> np.ndarray:
    """Rotations ``(..., 4)`` by ``angle (...)`` about unit ``axis (3,)``."""
    half = 0.5 * np.asarray(angle)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def perpendiculars(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``u (3,)`` to a right-handed frame."""
    t = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    v = np.cross(u, t)
    v /= np.linalg.norm(v)
    return v, np.cross(u, v)


def is_ancestor(parents, a: int, b: int) -> bool:
    """Whether joint ``a`` is above joint ``b`` (``b`` is in ``a``'s subtree, ``b != a``)."""
    k = int(parents[b])
    while k >= 0:
        if k == a:
            return True
        k = int(parents[k])
    return False


@dataclass
class Chain:
    """Joints from body ``A`` (exclusive; −1 is the world) to body ``B`` (inclusive).

    path: joint indices A→B (parents first). moving: those whose angles this chain solves (the
    others stay at their rest rotation). direction: ``(3,)`` unit bone direction in B's frame.
    """

    A: int
    B: int
    path: list
    moving: list
    direction: np.ndarray


def _joint_axes(skeleton, j) -> np.ndarray:
    n = int(skeleton.n_axes[j])
    if skeleton.kinds[j] == "prismatic":
        return np.zeros((0, 3))
    return skeleton.axes[j, :n]


def _letters(axes: np.ndarray) -> str | None:
    out = ""
    for a in axes:
        key = tuple(float(round(x, 9)) for x in a)
        if key not in _LETTERS:
            return None
        out += _LETTERS[key]
    return out


def chain_world(skeleton, chain: Chain, W_A, theta):
    """World rotation ``(T, 4)`` of B and the world axis ``(T, n, 3)`` of every angle."""
    W = W_A
    axes_w = []
    k = 0
    for j in chain.path:
        W = quat_multiply(W, skeleton.rest_rotations[j])
        if j in chain.moving:
            for a in _joint_axes(skeleton, j):
                axes_w.append(quat_apply(W, a))
                W = quat_multiply(W, quat_exp_axis(a, theta[:, k]))
                k += 1
    T = W.shape[0]
    return W, (np.stack(axes_w, axis=1) if axes_w else np.zeros((T, 0, 3)))


def _limits(skeleton, chain: Chain) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = [], []
    for j in chain.moving:
        n = len(_joint_axes(skeleton, j))
        lo += list(skeleton.lower[j, :n])
        hi += list(skeleton.upper[j, :n])
    return np.array(lo), np.array(hi)


def _initial(skeleton, chain: Chain, W_A, W_star, lo, hi) -> np.ndarray:
    """Angles that put the whole wanted rotation into the chain's first ball or hinge joint
    (exact when that joint has three axes and the rotation is inside its limits)."""
    T = W_star.shape[0]
    n = len(lo)
    theta = np.zeros((T, n))
    if not chain.moving:
        return theta
    j = chain.moving[0]
    axes = _joint_axes(skeleton, j)
    pre = W_A
    for x in chain.path:
        if x == j:
            break
        pre = quat_multiply(pre, skeleton.rest_rotations[x])
    post = np.array([1.0, 0.0, 0.0, 0.0])
    for x in chain.path[chain.path.index(j) + 1:]:
        post = quat_multiply(post, skeleton.rest_rotations[x])
    local = quat_multiply(quat_multiply(quat_conjugate(pre), W_star), quat_conjugate(post))
    motion = quat_multiply(quat_conjugate(skeleton.rest_rotations[j]), local)
    m = len(axes)
    if m == 1:
        a = axes[0]
        theta[:, 0] = 2.0 * np.arctan2(motion[:, 1:] @ a, motion[:, 0])
        theta[:, 0] = (theta[:, 0] + np.pi) % (2 * np.pi) - np.pi
        return theta
    letters = _letters(axes)
    if letters is None:
        return theta
    seq = letters if m == 3 else letters + next(c for c in "XYZ" if c not in letters)
    e = euler_from_quat(motion, seq)
    if m == 3:  # the other solution of a three-axis decomposition, if nearer the limits
        alt = np.stack([e[:, 0] + np.pi, np.pi - e[:, 1], e[:, 2] + np.pi], axis=-1)
        alt = (alt + np.pi) % (2 * np.pi) - np.pi

        def excess(x):
            return (np.maximum(lo[:3] - x, 0) + np.maximum(x - hi[:3], 0)).sum(-1)

        e = np.where((excess(alt) < excess(e) - 1e-12)[:, None], alt, e)
    theta[:, :m] = e[:, :m]
    return theta


def solve_chain(skeleton, chain: Chain, W_A, W_star, *, iterations: int = 15,
                twist_weight: float = 0.05, damping: float = 1e-4, limits: bool = True):
    """Angles ``(T, n)`` of the chain's moving joints that bring B closest to ``W_star``.

    W_A: ``(T, 4)`` world rotation of A (identity rows for the world). The residual is
    ``R u - R* u`` for B's bone direction ``u`` and, weighted by ``twist_weight``, for two
    directions across it. Returns ``(theta, W_B)`` with B's reached world rotation.
    """
    lo, hi = _limits(skeleton, chain)
    if not limits:
        lo, hi = np.full_like(lo, -np.inf), np.full_like(hi, np.inf)
    theta = _initial(skeleton, chain, W_A, W_star, lo, hi)
    theta = np.clip(theta, lo, hi)
    u1 = chain.direction
    u2, u3 = perpendiculars(u1)
    us = np.stack([u1, u2, u3])
    w = np.array([1.0, twist_weight, twist_weight])
    target = np.stack([quat_apply(W_star, u) for u in us], axis=1)  # (T, 3, 3)
    n = theta.shape[1]
    for _ in range(iterations if n else 0):
        W, axes_w = chain_world(skeleton, chain, W_A, theta)
        cur = np.stack([quat_apply(W, u) for u in us], axis=1)  # (T, 3, 3)
        r = (w[None, :, None] * (cur - target)).reshape(-1, 9)
        if float(np.max(np.abs(r))) < 1e-10:
            break
        # d(R u)/dθ_i = ω_i × (R u)
        J = w[None, :, None, None] * np.cross(axes_w[:, None, :, :], cur[:, :, None, :])
        J = J.transpose(0, 1, 3, 2).reshape(-1, 9, n)
        JtJ = J.transpose(0, 2, 1) @ J + damping * np.eye(n)
        step = np.linalg.solve(JtJ, (J.transpose(0, 2, 1) @ r[..., None]))[..., 0]
        new = np.clip(theta - step, lo, hi)
        if float(np.max(np.abs(new - theta))) < 1e-9:
            theta = new
            break
        theta = new
    W, _ = chain_world(skeleton, chain, W_A, theta)
    return theta, W


def local_rotations(skeleton, chain: Chain, theta) -> dict:
    """``{joint: (T, 4) local rotation}`` of the chain's moving joints for angles ``theta``."""
    out = {}
    k = 0
    for j in chain.moving:
        q = np.broadcast_to(skeleton.rest_rotations[j], (theta.shape[0], 4))
        for a in _joint_axes(skeleton, j):
            q = quat_multiply(q, quat_exp_axis(a, theta[:, k]))
            k += 1
        out[j] = q
    return out
