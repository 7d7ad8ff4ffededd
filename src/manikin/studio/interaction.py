"""Per-client joint manipulation: the rotation gizmo at the selected joint.

The gizmo is viser's transform controls, scoped to one client (``client.scene``), placed at the
selected joint and oriented with the joint's world frame: its three rings are the joint's local
X (red), Y (green) and Z (blue) axes. Dragging a ring turns the joint freely (the paper's
SphereSensor joint); the server converts the gizmo's world rotation to the joint's local rotation,
projects it onto the joint's DOF and limits, and writes the clamped result back to the gizmo, so
the browser never shows a pose the server did not accept. For the root of a free figure the
gizmo's arrows also move the figure.
"""

from __future__ import annotations

import numpy as np

from ..rotations.quaternion import quat_apply, quat_inverse, quat_multiply
from .gizmo import ClientGizmo, remove_quietly
from .scene import display_points, figure_radius
from .state import StudioError, StudioState


def _parent_world(fig, j: int, world_rotations: np.ndarray) -> np.ndarray:
    """Drawn world rotation of joint ``j``'s parent frame (the display turn for the root)."""
    p = int(fig.skeleton.parents[j])
    return fig.drawing.rotation if p < 0 else world_rotations[p]


class JointGizmo(ClientGizmo):
    """The rotation gizmo of one client. ``follow()`` moves it to the current selection."""

    def __init__(self, client, state: StudioState, limits=lambda: True):
        super().__init__(client, state)
        self.limits = limits

    def follow(self, force: bool = False) -> None:
        """Place the gizmo on this client's selected joint (or hide it)."""
        sel = self.state.selection(self.client.client_id)
        with self._lock:
            if sel is None:
                self._hide_handle()
                return
            if self._dragging and not force and self._target == (sel.figure_id, sel.joint):
                return  # the user is turning it: do not fight the pointer
            try:
                fig = self.state.figure(sel.figure_id)
            except StudioError:
                return
            jp, _, wr = display_points(fig)
            j = sel.joint
            movable = fig.skeleton.kinds[j] == "free" or j == 0
            self._show_controls((movable, fig.id), jp[j], wr[j], renew=self._target is None,
                                name="/manikin_gizmo", scale=GIZMO_PX, disable_sliders=True,
                                disable_axes=not movable)
            self._target = (sel.figure_id, j)

    async def _on_update(self, event) -> None:
        if event.client is None or self._target is None:
            return
        phase = event.phase
        fid, j = self._target
        try:
            fig = self.state.figure(fid)
        except StudioError:
            return
        if phase == "start":
            self._drag_started(f"rotate {fig.skeleton.names[j]} of {fig.name}")
        handle = event.target
        _, _, wr = display_points(fig)
        parent = _parent_world(fig, j, wr)
        local = quat_multiply(quat_inverse(parent), np.asarray(handle.wxyz, dtype=np.float64))
        try:
            with self.state.acting(self.client.client_id):
                applied = self.state.set_joint_rotation(fid, j, local, limits=self.limits())
                if j == 0:
                    root = fig.drawing.to_figure(np.asarray(handle.position, float))
                    if not np.allclose(root, fig.pose.root_position, atol=1e-9):
                        self.state.set_root_position(fid, root)
        except StudioError:  # someone else's avatar: snap back to the pose kept
            applied = fig.pose.rotations[j]
        world = quat_multiply(parent, applied)
        if abs(float(np.dot(world, np.asarray(handle.wxyz, float)))) < 1.0 - 1e-9:
            handle.wxyz = world  # the limits changed it: show the pose the server kept
        if phase == "end":
            self._drag_ended()


# ---- CylinderSensor rings -------------------------------------------------------------------
#: ring colours by axis letter: X red, Y green, Z blue (grey for a free hinge axis)
#: |cos| between the view and a ring's axis below which the ring counts as edge-on
GRAZING = 0.25
#: the most one pointer event may turn a DOF (radians): no jumps to a limit
MAX_STEP = 0.5
AXIS_COLORS = {"X": (230, 60, 60), "Y": (60, 190, 60), "Z": (60, 110, 235)}


def _torus(major: float = 1.0, minor: float = 0.035, n: int = 48, m: int = 8):
    """A torus about +Z as (vertices, faces)."""
    u = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    v = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    r = major + minor * np.cos(vv)
    verts = np.stack([r * np.cos(uu), r * np.sin(uu), minor * np.sin(vv)], -1).reshape(-1, 3)
    faces = []
    for i in range(n):
        for k in range(m):
            a, b = i * m + k, ((i + 1) % n) * m + k
            c, d = ((i + 1) % n) * m + (k + 1) % m, i * m + (k + 1) % m
            faces += [(a, b, c), (a, c, d)]
    return verts.astype(np.float32), np.array(faces, dtype=np.uint32)


TORUS = _torus()


def dof_frames(fig, j: int, world_rotations: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """For each DOF of joint ``j``: the drawn world frame it turns in and its world axis.

    DOF k of ``rest * R_0 * R_1 * ...`` turns about its axis expressed after the rest rotation
    and the DOF before it.
    """
    from ..rotations.quaternion import quat_from_axis_angle
    from . import posing

    frame = quat_multiply(_parent_world(fig, j, world_rotations), fig.skeleton.rest_rotations[j])
    out = []
    for dof in posing.joint_dofs(fig.skeleton, j):
        axis = np.array(dof.axis)
        out.append((frame.copy(), quat_apply(frame, axis)))
        frame = quat_multiply(frame, quat_from_axis_angle(axis, float(fig.angles[j, dof.index])))
    return out


def signed_angle(v0: np.ndarray, v1: np.ndarray, axis: np.ndarray) -> float:
    """Angle (radians) turning ``v0`` onto ``v1`` about ``axis`` (right hand)."""
    return float(np.arctan2(np.dot(axis, np.cross(v0, v1)), np.dot(v0, v1)))


def ray_plane(origin, through, center, normal) -> np.ndarray | None:
    """Where the ray from ``origin`` through ``through`` meets the plane (``center``,
    ``normal``); ``None`` when the ray runs (nearly) along the plane."""
    d = np.asarray(through, float) - np.asarray(origin, float)
    denom = float(np.dot(d, normal))
    if abs(denom) < 1e-6 * max(np.linalg.norm(d), 1e-12):
        return None
    t = float(np.dot(np.asarray(center, float) - origin, normal)) / denom
    return np.asarray(origin, float) + t * d


#: on-screen radius (CSS pixels, in an 800 px tall view) of the rings and the gizmos
RING_PX = 70
GIZMO_PX = 120


def screen_radius(client, point, pixels: float, view_height: float = 800.0) -> float:
    """World length (m) that ``pixels`` span at ``point`` in this client's view, so that
    manipulators keep one size on screen however far the camera is."""
    import math

    try:
        cam = client.camera
        dist = float(np.linalg.norm(np.asarray(cam.position, float) - point))
        fov = float(cam.fov)
    except (AssertionError, AttributeError, TypeError):  # no camera report yet
        dist, fov = 4.0, math.radians(45.0)
    return max(dist, 0.05) * 2.0 * math.tan(fov / 2.0) * pixels / view_height


class JointRings(ClientGizmo):
    """One ring per DOF of the selected joint (client-scoped). Dragging ring k turns DOF k
    about its axis by the angle the pointer sweeps around the joint, within the limits."""

    def __init__(self, client, state: StudioState, limits=lambda: True):
        super().__init__(client, state)
        self.limits = limits
        self.handles: list = []
        self._drag: dict | None = None
        self.radius = 0.1

    def _clear(self) -> None:
        remove_quietly(*self.handles)
        self.handles = []
        self._key = None

    def hide(self) -> None:
        with self._lock:
            self._clear()

    def remove(self) -> None:
        self.hide()

    def follow(self, force: bool = False) -> None:
        from . import posing

        sel = self.state.selection(self.client.client_id)
        with self._lock:
            if sel is None:
                self._clear()
                return
            try:
                fig = self.state.figure(sel.figure_id)
            except StudioError:
                return
            j = sel.joint
            dofs = posing.joint_dofs(fig.skeleton, j)
            jp, _, wr = display_points(fig)
            frames = dof_frames(fig, j, wr)
            key = (fig.id, j, len(dofs))
            radius = screen_radius(self.client, jp[j], RING_PX)
            if key != self._key:
                self._clear()
                verts, faces = TORUS
                for k, dof in enumerate(dofs):
                    color = AXIS_COLORS.get(dof.label, (150, 150, 150))
                    h = self.client.scene.add_mesh_simple(
                        f"/manikin_rings/{k}", verts, faces, color=color, opacity=0.85,
                        scale=radius * (1.0 + 0.12 * k), cast_shadow=False,
                        receive_shadow=False)
                    h.on_drag(self._make_drag(k))
                    self.handles.append(h)
                self._key = key
            from .scene import quat_from_z_to

            for k, (dof, h) in enumerate(zip(dofs, self.handles, strict=False)):
                frame, _axis = frames[k]
                to_axis = quat_from_z_to(np.array([dof.axis]))[0]
                h.wxyz = quat_multiply(frame, to_axis)
                h.position = jp[j]
                size = radius * (1.0 + 0.12 * k)
                if abs(float(np.ravel(h.scale)[0]) - size) > 1e-3 * size:
                    h.scale = (size, size, size)
            self.radius = radius

    def _make_drag(self, k: int):
        async def on_drag(event) -> None:
            cid = self.client.client_id
            if event.phase == "start":
                sel = self.state.selection(cid)
                if sel is not None:
                    fig = self.state.figure(sel.figure_id)
                    self.state.begin_step(cid, f"turn {fig.skeleton.names[sel.joint]} of "
                                               f"{fig.name}")
            try:
                with self.state.acting(self.client.client_id):
                    self.drag(k, event.phase, np.asarray(event.start_position, float),
                              np.asarray(event.end_position, float),
                              np.asarray(self.client.camera.position, float))
            except StudioError:  # e.g. someone else's avatar: nothing changes
                self._drag = None
            finally:
                if event.phase == "end":
                    self.state.end_step(cid)
        return on_drag

    def drag(self, k: int, phase: str, grab, pointer, camera) -> float | None:
        """One drag event on ring ``k``: ``grab`` the world point first hit, ``pointer`` the
        pointer on viser's drag plane, ``camera`` the camera position (all drawn world
        coordinates). Returns the DOF value the server kept."""
        sel = self.state.selection(self.client.client_id)
        if sel is None:
            return None
        fig = self.state.figure(sel.figure_id)
        j = sel.joint
        jp, _, wr = display_points(fig)
        frames = dof_frames(fig, j, wr)
        if k >= len(frames):
            return None
        axis = frames[k][1]
        center = jp[j]
        view = center - np.asarray(camera, float)
        view /= max(np.linalg.norm(view), 1e-12)
        # a ring seen nearly edge-on: the pointer's plane hit runs off to infinity and would
        # throw the DOF to a limit; turn by the pointer's motion along the ring instead
        grazing = abs(float(np.dot(view, axis))) < GRAZING
        hit = None if grazing else ray_plane(camera, pointer, center, axis)
        v = (pointer if hit is None else hit) - center
        v = v - np.dot(v, axis) * axis
        if phase == "start" or self._drag is None or self._drag["k"] != k:
            g = grab - center
            g = g - np.dot(g, axis) * axis
            self._drag = {"k": k, "last": g if np.linalg.norm(g) > 1e-9 else v,
                          "value": float(fig.angles[j, k]), "key": (fig.id, j),
                          "pointer": np.asarray(pointer, float), "grab": g}
        d = self._drag
        if d["key"] != (fig.id, j):
            return None
        if grazing:
            g = d["grab"]
            tangent = np.cross(axis, g)
            n = np.linalg.norm(tangent)
            if n > 1e-9:
                step = float(np.dot(np.asarray(pointer, float) - d["pointer"], tangent / n))
                d["value"] += float(np.clip(step / max(np.linalg.norm(g), 1e-6),
                                            -MAX_STEP, MAX_STEP))
            d["pointer"] = np.asarray(pointer, float)
            d["last"] = v
        elif np.linalg.norm(v) > 1e-9 and np.linalg.norm(d["last"]) > 1e-9:
            d["value"] += float(np.clip(signed_angle(d["last"], v, axis), -MAX_STEP, MAX_STEP))
            d["last"] = v
            d["pointer"] = np.asarray(pointer, float)
        if self.limits():
            # a turning ring stops at its limit, as X3D's CylinderSensor between minAngle and
            # maxAngle: the drag's own angle is clipped, so it never wraps to the far bound and
            # turning back moves at once
            d["value"] = float(np.clip(d["value"], fig.skeleton.lower[j, k],
                                       fig.skeleton.upper[j, k]))
        kept = self.state.set_dof(fig.id, j, k, d["value"], limits=self.limits())
        if phase == "end":
            self._drag = None
        return kept


# ---- SphereSensor: drag a joint, its parent turns freely -------------------------------------
def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shortest wxyz rotation taking direction ``a`` onto direction ``b``."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    q = np.concatenate([[1.0 + float(np.dot(a, b))], np.cross(a, b)])
    if q[0] < 1e-9:  # opposite: half turn about any perpendicular axis
        p = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(p) < 1e-6:
            p = np.cross(a, [0.0, 1.0, 0.0])
        q = np.concatenate([[0.0], p])
    return q / np.linalg.norm(q)


class BallDrag:
    """Dragging a joint's sphere turns its parent joint freely about the parent's centre (the
    paper's SphereSensor joint): the bone follows the pointer, within the parent's limits or
    not."""

    def __init__(self, state: StudioState, limits=lambda: True):
        self.state = state
        self.limits = limits
        self._drag: dict | None = None

    def drag(self, figure_id: str, joint: int, phase: str, grab, pointer) -> np.ndarray | None:
        """A drag of ``joint``'s sphere: its parent turns (``turn``)."""
        p = int(self.state.figure(figure_id).skeleton.parents[joint])
        return None if p < 0 else self.turn(figure_id, p, phase, grab, pointer)

    def turn(self, figure_id: str, p: int, phase: str, grab, pointer) -> np.ndarray | None:
        """Turn joint ``p`` about its centre so that the drawn point ``grab`` (where the drag
        started, on anything ``p`` carries) follows ``pointer``; returns the local rotation
        applied."""
        fig = self.state.figure(figure_id)
        jp, _, wr = display_points(fig)
        if phase == "start" or self._drag is None or self._drag["joint"] != (figure_id, p):
            self._drag = {"joint": (figure_id, p), "v0": np.asarray(grab, float) - jp[p],
                          "world": wr[p].copy()}
        d = self._drag
        v1 = np.asarray(pointer, float) - jp[p]
        if np.linalg.norm(v1) < 1e-9 or np.linalg.norm(d["v0"]) < 1e-9:
            return None
        turned = quat_multiply(_rotation_between(d["v0"], v1), d["world"])
        local = quat_multiply(quat_inverse(_parent_world(fig, p, wr)), turned)
        applied = self.state.set_joint_rotation(figure_id, p, local, limits=self.limits())
        if phase == "end":
            self._drag = None
        return applied


class SelectionMarker(ClientGizmo):
    """A translucent yellow sphere around this client's selected joint (client-scoped)."""

    COLOR = (255, 200, 0)

    def __init__(self, client, state: StudioState):
        super().__init__(client, state)
        self._labels: dict = {}  # joint index -> label handle (the selected joint, neighbours)

    def _show_labels(self, fig, j: int, jp) -> None:  # caller holds the lock
        """Names in 3D at the selected joint and its neighbours (parent and children)."""
        from .names import friendly_name

        sk = fig.skeleton
        near = [j] + ([int(sk.parents[j])] if sk.parents[j] >= 0 else []) + \
            [int(k) for k in np.flatnonzero(sk.parents == j)][:4]
        want = {k: (f"▶ {friendly_name(sk.names[k])}" if k == j else
                    friendly_name(sk.names[k])) for k in near}
        key = (fig.id,)
        for k in list(self._labels):
            if k[0] != key[0] or k[1] not in want or self._labels[k].text != want[k[1]]:
                self._labels.pop(k).remove()
        for k, text in want.items():
            h = self._labels.get((fig.id, k))
            if h is None:
                self._labels[(fig.id, k)] = self.client.scene.add_label(
                    f"/manikin_labels/{k}", text, position=jp[k], anchor="bottom-left",
                    font_size_mode="screen", font_screen_scale=0.8 if k == j else 0.6)
            elif not np.allclose(h.position, jp[k]):
                h.position = jp[k]

    def _clear_labels(self) -> None:
        remove_quietly(*self._labels.values())
        self._labels = {}

    def follow(self, force: bool = False) -> None:
        sel = self.state.selection(self.client.client_id)
        with self._lock:
            if sel is None:
                if self._handle is not None and self._handle.visible:
                    self._handle.visible = False
                self._clear_labels()
                return
            try:
                fig = self.state.figure(sel.figure_id)
            except StudioError:
                return
            jp, _, _ = display_points(fig)
            self._show_labels(fig, sel.joint, jp)
            if self._handle is None or self._key != fig.id:
                if self._handle is not None:
                    self._handle.remove()
                self._handle = self.client.scene.add_icosphere(
                    "/manikin_selected", radius=1.9 * figure_radius(fig), color=self.COLOR,
                    opacity=0.45, cast_shadow=False, receive_shadow=False,
                    position=jp[sel.joint])
                self._key = fig.id
            else:
                self._handle.position = jp[sel.joint]
                if not self._handle.visible:
                    self._handle.visible = True

    def remove(self) -> None:
        with self._lock:
            self._clear_labels()
        super().remove()
