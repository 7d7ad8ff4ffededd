"""``FKModel``, the prepared per-pose FK (a compiled call bound to reused buffers): the same bits
as ``forward_kinematics``, and clear refusals."""

import pickle

import numpy as np
import pytest

from manikin import FKModel, forward_kinematics, models
from manikin.constraints import random_rotations
from manikin.errors import ShapeError


@pytest.fixture(scope="module")
def figure():
    sk = models.humanoid(loa=2)
    rot = random_rotations(sk, 3, seed=3)
    root = np.random.default_rng(3).normal(size=(3, 3))
    return sk, rot, root


def test_prepared_model_matches_and_reuses_its_buffers(figure):
    sk, rot, root = figure
    model = FKModel(sk)
    wr, wp = forward_kinematics(sk, rot[:2], root[:2])
    views = model.world_rotations, model.world_positions
    assert model(np.ascontiguousarray(rot[0]), root[0].copy()) is None
    np.testing.assert_array_equal(model.world_rotations, wr[0])
    np.testing.assert_array_equal(model.world_positions, wp[0])
    model(rotations=np.ascontiguousarray(rot[1]), root_position=root[1].copy())
    assert model.world_rotations is views[0] and model.world_positions is views[1]  # overwritten
    assert np.shares_memory(model.world_positions, model.world)
    np.testing.assert_array_equal(views[1], wp[1])
    np.testing.assert_array_equal(model.world[:, :4], wr[1])
    np.testing.assert_array_equal(model.world[:, 4:], wp[1])


def test_prepared_model_takes_any_float64_layout(figure):
    sk, rot, root = figure
    model = FKModel(sk)
    _, wp = forward_kinematics(sk, rot[1], root[1])
    readonly = np.ascontiguousarray(rot[1])
    readonly.setflags(write=False)
    strided = np.zeros((len(sk.names), 8))
    strided[:, ::2] = rot[1]
    for q, r in ((readonly, root[1]), (np.asfortranarray(rot[1]), root[1]),
                 (strided[:, ::2], np.repeat(root[1], 2)[::2])):
        model.world[:] = 0.0
        model(q, r)
        np.testing.assert_array_equal(model.world_positions, wp)


def test_prepared_model_refuses_other_inputs_and_writes_nothing(figure):
    sk, rot, root = figure
    model = FKModel(sk)
    model(np.ascontiguousarray(rot[0]), root[0].copy())
    before = model.world.copy()
    for q, r in ((rot[0][:3], root[0]), (rot[0][:, :3], root[0]), (rot[0], root[0][:2])):
        with pytest.raises(ShapeError, match="FKModel: expected rotations"):
            model(np.ascontiguousarray(q), np.ascontiguousarray(r))
    for q, r in ((rot[:2], root[0]), (rot[0].tolist(), root[0]), (rot[0].astype(np.float32),
                                                                     root[0])):
        with pytest.raises(ShapeError, match=r"FKModel: expected float64 arrays rotations "
                                             r"\(J, 4\) and root_position \(3,\), got rotations"):
            model(q, r)
    np.testing.assert_array_equal(model.world, before)  # a refused call writes nothing
    assert repr(model) == f"FKModel({len(sk.names)} joints)"


def test_a_pickled_model_is_a_new_model_of_the_same_skeleton(figure):
    sk, rot, root = figure
    model = FKModel(sk)
    copy = pickle.loads(pickle.dumps(model))
    assert isinstance(copy, FKModel) and not np.shares_memory(copy.world, model.world)
    copy(rot[2], root[2])
    np.testing.assert_array_equal(copy.world_positions, forward_kinematics(sk, rot[2], root[2])[1])
