"""The studio's panel without a browser: tabs, help, the per-user display switch, the IK chain
shown. Real servers and real websocket clients speaking viser's protocol."""

from __future__ import annotations

import time

import numpy as np
import pytest
from helpers.studio_client import Client, client_session
from helpers.studio_figures import family_state
from helpers.waiting import wait_for

pytest.importorskip("viser")

from manikin.studio.app import Studio  # noqa: E402
from manikin.studio.panels import MODE_HELP, MODES  # noqa: E402


@pytest.fixture(scope="module")
def studio():
    s = Studio(family_state(), port=0, autosave_interval=60).start()
    yield s
    s.stop()


@pytest.fixture()
def sessions(studio):
    clients = [Client(studio.port, studio.auth_headers()) for _ in range(2)]
    made = [client_session(studio, c)[0] for c in clients]
    yield made
    for c in clients:
        c.close()


def _inside(handle, container) -> bool:
    """Whether a GUI handle sits (at any depth) in ``container`` (a tab or folder)."""
    gui = handle._impl.gui_api
    cid = handle._impl.parent_container_id
    while cid not in ("root", container._id if hasattr(container, "_id") else
                      container._impl.uuid):
        parent = gui._container_handle_from_uuid.get(cid)
        if parent is None or not hasattr(parent, "_impl"):
            return False
        cid = parent._impl.parent_container_id
    return cid != "root"


def test_the_panel_is_tabs_with_a_help_tab(sessions):
    s, _ = sessions
    assert list(s.tab) == ["Pose", "Animate", "Figures", "Files", "View", "Help"]
    for handle, tab in ((s.mode_dd, "Pose"), (s.ik_method_dd, "Pose"),
                        (s.timeline.time_slider, "Animate"), (s.frame_slider, "Animate"),
                        (s.library_dd, "Figures"), (s.claim_btn, "Figures"),
                        (s.export_btn, "Files"), (s.display_dd, "View"),
                        (s.units_dd, "View"), (s.help_md, "Help")):
        assert _inside(handle, s.tab[tab]), (handle.label if hasattr(handle, "label") else
                                             handle, tab)
    assert not _inside(s.mode_dd, s.tab["Help"]) and not _inside(s.figure_dd, s.tab["Pose"])
    text = s.help_md.content
    for mode in MODES:
        assert f"**{mode}**: {MODE_HELP[mode]}" in text
    for keys in ("Ctrl+Z", "Ctrl+Shift+Z", "| R |", "| G |", "| F |", "| Home |", "| M |",
                 "| K |"):
        assert keys in text, keys
    assert "orbit the camera" in text
    # the IK settings are shown in IK drag mode only
    assert not s.ik_folder.visible
    s.set_mode("IK drag")
    assert s.ik_folder.visible
    s.set_mode("rings")
    assert not s.ik_folder.visible


def test_the_display_switch_is_per_user(studio, sessions):
    from manikin.studio.scene import DISPLAY_PARTS

    a, b = sessions
    names = {part: {v.nodes()[part].name for v in studio.all_views() if part in v.nodes()}
             for part in ("body", "ghost", "joints", "bones")}

    def shown(session):
        return {part for part, ns in names.items() if not ns & session.view.hidden()}

    assert shown(a) == shown(b) == {"body"}
    a.set_display("skeleton")
    assert shown(a) == {"joints", "bones"} and shown(b) == {"body"}
    assert a.display_dd.value == "skeleton" and b.display_dd.value == "body"
    b.set_display("both")
    assert shown(b) == set(DISPLAY_PARTS["both"]) and shown(a) == {"joints", "bones"}
    # a figure added later is drawn in each user's own display
    from manikin.studio.app import add_on_ground

    fig = add_on_ground(studio.state, studio.state.figure("child").skeleton, x=4.0,
                        name="Late")
    wait_for(lambda: fig.id in studio.views and
             studio.views[fig.id].body.name in a.view.hidden(), what="the late figure")
    assert studio.views[fig.id].joints.name not in b.view.hidden()
    assert studio.views[fig.id].body.name in b.view.hidden()
    assert studio.views[fig.id].ghost.name not in b.view.hidden()
    studio.state.remove_figure(fig.id)


def test_an_ik_drag_shows_its_chain(studio, sessions):
    import asyncio

    import numpy as np
    from viser import TransformControlsEvent

    from manikin.studio.scene import display_points

    s, other = sessions
    fig = studio.state.figure("adult")
    j = fig.skeleton.index("l_radiocarpal" if "l_radiocarpal" in fig.skeleton else "l_wrist")
    s.select("adult", j)
    s.set_mode("IK drag")
    gizmo = wait_for(lambda: s.ik._handle, what="the IK gizmo")
    start = display_points(fig)[0][j]

    def send(phase, position):
        gizmo._impl.position = np.asarray(position, dtype=np.float64)
        event = TransformControlsEvent(client=s.client, client_id=s.client.client_id,
                                       target=gizmo, phase=phase)
        asyncio.run_coroutine_threadsafe(s.ik._on_update(event),
                                         studio.server._event_loop).result(300)

    send("start", start)
    assert s.ik.chain == [] and s.ik._chain_handle is None  # nothing moved yet
    for k in range(1, 4):
        send("update", start + np.array([0.0, 0.1, 0.1]) * k / 3)
        assert s.ik.last_error is None, s.ik.last_error
    chain = set(s.ik.chain)
    assert {"l_shoulder", "l_elbow"} <= chain, chain
    assert not any(n.startswith("r_") for n in chain) or "r_shoulder" not in chain
    handle = s.ik._chain_handle
    assert handle is not None and handle.name == "/manikin_ik_chain"
    from manikin.studio.body import body_shapes

    shapes = body_shapes(fig.skeleton)
    moved = [fig.skeleton.index(n) for n in s.ik.chain]
    assert len(handle.batched_positions) == int(np.isin(shapes.joint, moved).sum())
    assert other.ik._chain_handle is None  # only the dragging user sees it
    send("end", start + np.array([0.0, 0.1, 0.1]))
    assert s.ik._chain_handle is None and s.ik.chain == []
    s.set_mode("rings")


def _short_walk(frames: int = 30) -> bytes:
    """The CMU walk (tests/data/bvh) cut to its first ``frames`` frames."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "data" / "bvh" / "cmu_12_01_walk.bvh").read_text()
    head, motion = text.split("MOTION", 1)
    lines = motion.strip().splitlines()
    body = [ln for ln in lines[2:] if ln.strip()][:frames]
    return (head + f"MOTION\nFrames: {frames}\n{lines[1]}\n" + "\n".join(body) + "\n").encode()


def test_retarget_onto_a_figure_is_one_undoable_import(studio, sessions):
    s, other = sessions
    before = [f.id for f in studio.state.figures()]
    fig = s.retarget_file("walk.bvh", _short_walk(), "child", 1.2)
    assert fig is not None, s.retarget_md.content
    assert fig.name == "walk on child" and "Retargeted `walk.bvh`" in s.retarget_md.content
    assert fig.clip is not None and fig.clip.n_frames == 30
    assert fig.skeleton.height() == pytest.approx(1.2, rel=0.08)
    assert fig.skeleton.names == studio.state.figure("child").skeleton.names  # H-Anim LOA2
    assert fig.source["retarget"] == "child"
    assert s.state.undo_label(s.client.client_id) == f"add {fig.name}"
    assert other.state.undo_label(other.client.client_id) != f"add {fig.name}"
    assert s.undo() == f"add {fig.name}"
    assert [f.id for f in studio.state.figures()] == before
    # a file without frames, or one that does not parse: a message, nothing added
    assert s.retarget_file("broken.bvh", b"HIERARCHY\nROOT hips\n{\n") is None
    assert "broken.bvh" in s.retarget_md.content and "Retarget failed" in s.retarget_md.content
    assert [f.id for f in studio.state.figures()] == before


def test_an_upload_is_parsed_once_and_undone_in_one_step(studio, sessions, monkeypatch):
    import manikin.io.gltf as gltf
    from manikin.studio.exchange import export_bytes

    s, _ = sessions
    name, data = export_bytes(studio.state, "child", "glTF")
    calls = []
    real = gltf.load_gltf

    def counting(*args, **kwargs):
        calls.append(kwargs.get("allow_external"))
        return real(*args, **kwargs)

    monkeypatch.setattr(gltf, "load_gltf", counting)
    before = [f.id for f in studio.state.figures()]
    fig = s.import_file(name, data)
    assert fig is not None, s.exchange_md.content
    assert calls == [False]  # parsed once, with no external file allowed
    assert s.undo() == f"add {fig.name}"
    assert [f.id for f in studio.state.figures()] == before


def test_a_drag_on_a_bone_or_body_part_turns_its_joint(studio, sessions):
    """Free rotate: a drag that starts on the forearm (bone or body part, e.g. a forearm
    pointing at the camera covers the wrist's sphere) turns the elbow; before, bones had no
    drag handler, so such a drag fell through to the camera."""
    import asyncio
    from types import SimpleNamespace

    import numpy as np

    from manikin.studio.scene import display_points

    s, _ = sessions
    s.set_mode("free rotate")
    view = studio.views["adult"]
    sk = view.skeleton
    elbow = sk.index("l_elbow")
    for mesh, index in ((view.bones, int(np.flatnonzero(view.start == elbow)[0])),
                        (view.body, int(np.flatnonzero(view.shapes.joint == elbow)[0]))):
        fig = studio.state.figure("adult")
        jp = display_points(fig)[0]
        tip = jp[int(np.flatnonzero(sk.parents == elbow)[0])]
        grab = 0.5 * (jp[elbow] + tip)
        before = fig.pose.rotations[elbow].copy()
        (callback,) = [e.callback for e in mesh._impl.drag_cb]
        for phase, end in (("start", grab), ("update", grab + [0.0, 0.06, 0.04]),
                           ("end", grab + [0.0, 0.1, 0.06])):
            event = SimpleNamespace(client=s.client, client_id=s.client.client_id,
                                    instance_index=index, phase=phase,
                                    start_position=tuple(grab), end_position=tuple(end))
            asyncio.run_coroutine_threadsafe(callback(event), studio.server._event_loop).result(20)
        after = studio.state.figure("adult").pose.rotations[elbow]
        assert abs(float(np.dot(before, after))) < 1.0 - 1e-6, mesh.name
        assert s.state.undo_label(s.client.client_id) == "turn l_elbow of Adult"
        s.undo()
    s.set_mode("rings")


def test_free_rotate_steps_never_jump_a_shoulder_to_its_limits():
    """Small gizmo turns (2°) of the adult's left shoulder from random poses inside its limits:
    near its gimbal lock (Z at 90°) the clipped Euler decomposition used to swing the shoulder
    by up to 77° on one update and back on the next."""
    import math

    import numpy as np

    from manikin import models
    from manikin.rotations.quaternion import quat_from_axis_angle, quat_multiply
    from manikin.studio.app import add_on_ground
    from manikin.studio.state import StudioState

    st = StudioState()
    sk = models.humanoid(stature=1.75, loa=2, age="adult")
    add_on_ground(st, sk, x=0.0, figure_id="a")
    j = sk.index("l_shoulder")
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(6):
        st.reset_pose("a")
        for d, a in enumerate(rng.uniform(sk.lower[j], sk.upper[j])):
            st.set_dof("a", j, d, float(a))
        q = st.figure("a").pose.rotations[j].copy()
        for _ in range(30):
            axis = rng.normal(size=3)
            req = quat_multiply(q, quat_from_axis_angle(axis / np.linalg.norm(axis),
                                                        math.radians(2)))
            applied = st.set_joint_rotation("a", j, req)
            step = 2 * math.degrees(math.acos(min(1.0, abs(float(np.dot(applied, q))))))
            worst = max(worst, step)
            q = applied
            a = st.figure("a").angles[j]
            assert np.all(a >= sk.lower[j] - 1e-9) and np.all(a <= sk.upper[j] + 1e-9)
    assert worst < 10.0, worst  # the requested turn is 2°; before the fix 65°


def test_one_edit_computes_the_figure_fk_once_for_every_client(studio, sessions, monkeypatch):
    """§8: with C browsers watching (here 2 sessions, one with rings on the edited joint), an
    edit costs one FK of the figure: the render pass and every panel share the figure's cached
    world pose (before: 2C+2)."""
    import manikin.kinematics as kinematics

    s, other = sessions
    fig = studio.state.figure("dog")
    j = int(np.flatnonzero(np.array(fig.skeleton.n_axes) > 0)[1])
    s.select("dog", j)
    other.select("dog", j)
    wait_for(lambda: studio.push_count and not studio._dirty, what="a quiet scene")
    calls = []
    real = kinematics.forward_kinematics

    def counting(skeleton, *args, **kwargs):
        calls.append(skeleton.name)
        return real(skeleton, *args, **kwargs)

    monkeypatch.setattr(kinematics, "forward_kinematics", counting)
    pushes = studio.push_count
    with studio.state.acting(s.client.client_id):
        studio.state.set_dof("dog", j, 0, 0.2)
    wait_for(lambda: studio.push_count > pushes and not studio._dirty, what="the push")
    time.sleep(0.5)
    assert calls.count(fig.skeleton.name) == 1, calls
