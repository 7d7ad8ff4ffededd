"""Helpers shared by the rotation tests (sampling and comparison up to quaternion sign)."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

SHAPES = [(), (1,), (3, 1, 2)]
DTYPES = [np.float32, np.float64]
KINDS = ["uniform", "near_identity", "near_pi"]


def tol(dtype) -> float:
    return 2e-5 if np.dtype(dtype) == np.float32 else 1e-12


def random_quats(rng: np.random.Generator, shape, dtype=np.float64, kind="uniform") -> np.ndarray:
    """Unit wxyz quaternions: uniform on SO(3), within ~1e-2 rad of identity, or near 180°."""
    v = rng.standard_normal((*shape, 3))
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    if kind == "uniform":
        q = rng.standard_normal((*shape, 4))
    elif kind == "near_identity":
        angle = 10.0 ** rng.uniform(-9, -2, shape)
        q = np.concatenate([np.cos(angle / 2)[..., None], np.sin(angle / 2)[..., None] * v], -1)
    elif kind == "near_pi":
        angle = np.pi - 10.0 ** rng.uniform(-9, -2, shape)
        q = np.concatenate([np.cos(angle / 2)[..., None], np.sin(angle / 2)[..., None] * v], -1)
    else:
        raise ValueError(kind)
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return q.astype(dtype)


def sign_free_error(q1, q2) -> float:
    """Largest componentwise difference between q1 and ±q2 (sign chosen per quaternion)."""
    q1 = np.asarray(q1, dtype=np.float64)
    q2 = np.asarray(q2, dtype=np.float64)
    d_plus = np.max(np.abs(q1 - q2), axis=-1)
    d_minus = np.max(np.abs(q1 + q2), axis=-1)
    return float(np.max(np.minimum(d_plus, d_minus), initial=0.0))


def assert_same_rotation(q1, q2, atol):
    err = sign_free_error(q1, q2)
    assert err <= atol, f"quaternions differ by {err:.3g} (> {atol:.3g}) up to sign"


def wrap_diff(a, b):
    """Angle difference wrapped into [-π, π]."""
    return (np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi


samples = st.tuples(
    st.sampled_from(SHAPES),
    st.sampled_from(DTYPES),
    st.sampled_from(KINDS),
    st.integers(0, 2**32 - 1),
)
