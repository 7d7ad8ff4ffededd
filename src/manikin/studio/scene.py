"""Drawing figures with viser's batched meshes: per figure one mesh of ellipsoids (the body,
``body.py``), one of spheres (joints) and one of cylinders (bones, the skeleton view), so a
figure of any size costs three scene updates per frame.

``figure_geometry`` is a pure function (world positions -> instance transforms) so that it can be
tested and benchmarked without a server; ``FigureView`` owns the viser handles of one figure.
"""

from __future__ import annotations

import numpy as np

from .state import Figure


def _unit_cylinder(segments: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A cylinder of radius 1 from z=0 to z=1 (capped), as (vertices, faces)."""
    t = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(t), np.sin(t)], axis=1)
    bottom = np.concatenate([ring, np.zeros((segments, 1))], axis=1)
    top = np.concatenate([ring, np.ones((segments, 1))], axis=1)
    verts = np.concatenate([bottom, top, [[0, 0, 0], [0, 0, 1]]]).astype(np.float32)
    faces = []
    cb, ct = 2 * segments, 2 * segments + 1
    for i in range(segments):
        k = (i + 1) % segments
        faces += [(i, k, segments + k), (i, segments + k, segments + i)]
        faces += [(cb, k, i), (ct, segments + i, segments + k)]
    return verts, np.array(faces, dtype=np.uint32)


def _icosphere(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """A unit icosphere as (vertices, faces)."""
    p = (1.0 + 5.0 ** 0.5) / 2.0
    v = [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p), (0, -1, -p),
         (0, 1, -p), (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(x, float) / np.linalg.norm(x) for x in v]
    faces = f
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def mid(a, b, cache=cache):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(verts, dtype=np.float32), np.array(faces, dtype=np.uint32)


SPHERE = _icosphere(2)
BODY_SPHERE = _icosphere(2)  # 320 faces: software WebGL draws ~300 parts a frame
#: how figures are drawn: the body (ellipsoids), the skeleton (joint spheres and bone sticks),
#: or both (the body see-through over the skeleton)
DISPLAYS = ("body", "skeleton", "both")
#: the parts of a figure each display shows (``FigureView.nodes`` keys)
DISPLAY_PARTS = {"body": ("body",), "skeleton": ("joints", "bones"),
                 "both": ("ghost", "joints", "bones")}
CYLINDER = _unit_cylinder(12)


def bone_pairs(figure: Figure) -> tuple[np.ndarray, np.ndarray]:
    """``(start, end)`` index arrays of the bones: parent -> joint, then joint -> end site
    (end-site indices offset by J). Bone ``b`` is turned by joint ``start[b]``."""
    sk = figure.skeleton
    J = len(sk.names)
    kids = np.flatnonzero(sk.parents >= 0)
    start = np.concatenate([sk.parents[kids], sk.end_site_parents]).astype(np.int64)
    end = np.concatenate([kids, J + np.arange(len(sk.end_site_names))]).astype(np.int64)
    return start, end


def quat_from_z_to(d: np.ndarray) -> np.ndarray:
    """wxyz rotations ``(N, 4)`` taking +Z onto the unit directions ``d (N, 3)``."""
    q = np.empty((len(d), 4))
    q[:, 0] = 1.0 + d[:, 2]
    q[:, 1] = -d[:, 1]
    q[:, 2] = d[:, 0]
    q[:, 3] = 0.0
    flip = q[:, 0] < 1e-9  # d = -Z: half turn about X
    q[flip] = (0.0, 1.0, 0.0, 0.0)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def display_points(figure: Figure):
    """Drawn world positions (metres) of the joints ``(J, 3)`` and end sites ``(E, 3)``, and
    the joints' drawn world rotations ``(J, 4)`` (the display turn included): read-only, from
    the figure's ``world_pose`` (computed once per edit)."""
    return figure.world_pose.drawn()


def figure_radius(figure: Figure) -> float:
    """Joint sphere radius (metres) for a figure: a fixed fraction of its drawn height."""
    h = figure.skeleton.height() * figure.drawing.scale
    return float(np.clip(0.018 * max(h, 0.3), 0.008, 0.05))


def figure_geometry(figure: Figure, start=None, end=None, points=None):
    """Instance transforms: joint positions ``(J, 3)``, bone positions ``(B, 3)``, bone
    rotations ``(B, 4)`` and bone scales ``(B, 3)`` (radius, radius, length)."""
    if start is None:
        start, end = bone_pairs(figure)
    jp, ep, _ = display_points(figure) if points is None else points
    pts = np.concatenate([jp, ep]) if len(ep) else jp
    a, b = pts[start], pts[end]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    safe = np.where(length > 1e-12, length, 1.0)[:, None]
    u = np.where(length[:, None] > 1e-12, d / safe, np.array([0.0, 1.0, 0.0]))
    r = 0.55 * figure_radius(figure)
    scales = np.stack([np.full_like(length, r), np.full_like(length, r), length], axis=1)
    return jp, a, quat_from_z_to(u), scales


def body_instances(figure: Figure, shapes, points=None):
    """Body part instances ``(wxyz (P, 4), positions (P, 3), scales (P, 3))`` in drawn world
    coordinates for ``shapes`` (``body.body_shapes``): the drawn joint frames already hold the
    display turn, so only the scale is applied here."""
    from ..rotations.quaternion import quat_apply, quat_multiply

    jp, _, wr = display_points(figure) if points is None else points
    s = figure.drawing.scale
    r = wr[shapes.joint]
    pos = jp[shapes.joint] + quat_apply(r, shapes.offset * s)
    return (quat_multiply(r, shapes.rotation).astype(np.float32), pos.astype(np.float32),
            (shapes.semi * s).astype(np.float32))


class FigureView:
    """The shared viser nodes of one figure under ``/figures/<id>/``: ``body`` (opaque),
    ``ghost`` (the body see-through, for the *both* display), ``joints`` and ``bones``. All are
    visible in the shared scene; each browser hides the ones its display does not show
    (``ClientDisplay``), so the display is per user while the pose is pushed once for all."""

    def __init__(self, scene, figure: Figure, on_click=None, on_drag=None):
        from .body import body_shapes

        self.figure_id = figure.id
        self.skeleton = figure.skeleton
        self.scene = scene
        self.start, self.end = bone_pairs(figure)
        self.radius = figure_radius(figure)
        self.shapes = body_shapes(figure.skeleton)
        points = display_points(figure)
        jp, bp, bq, bs = figure_geometry(figure, self.start, self.end, points)
        self._jp = jp
        J = len(jp)
        base = f"/figures/{figure.id}"
        verts, faces = SPHERE
        self.joints = scene.add_batched_meshes_simple(
            f"{base}/joints", verts, faces, np.tile([1.0, 0, 0, 0], (J, 1)), jp,
            batched_scales=np.full(J, self.radius), batched_colors=figure.color, lod="off",
            cast_shadow=False, receive_shadow=False)
        self.body = self.ghost = None
        if len(self.shapes.joint):
            bq_, bp_, bs_ = body_instances(figure, self.shapes, points)
            bverts, bfaces = BODY_SPHERE
            skin = figure.color
            self.body, self.ghost = (scene.add_batched_meshes_simple(
                f"{base}/{name}", bverts, bfaces, bq_, bp_, batched_scales=bs_,
                batched_colors=skin, lod="off", cast_shadow=False, receive_shadow=False,
                opacity=opacity) for name, opacity in (("body", None), ("ghost", 0.45)))
        cverts, cfaces = CYLINDER
        self.bones = None
        if len(bp):
            shade = tuple(int(0.85 * c + 0.15 * 255) for c in figure.color)
            self.bones = scene.add_batched_meshes_simple(
                f"{base}/bones", cverts, cfaces, bq, bp, batched_scales=bs,
                batched_colors=shade, lod="off", cast_shadow=False, receive_shadow=False)
        if on_drag is not None:  # on_drag(figure id, the joint that turns, event)
            parents = self.skeleton.parents

            def turning(joint_of):
                async def drag(event):
                    i = event.instance_index
                    j = None if i is None else int(joint_of[int(i)])
                    if j is not None and j >= 0:
                        on_drag(self.figure_id, j, event)
                return drag

            # a joint's sphere turns its parent; a bone or a body part turns the joint that
            # carries it (so a drag that starts on a foreshortened forearm turns the elbow
            # instead of falling through to the camera)
            self.joints.on_drag(turning(parents))
            if self.bones is not None:
                self.bones.on_drag(turning(self.start))
            if self.body is not None:
                for mesh in (self.body, self.ghost):
                    mesh.on_drag(turning(self.shapes.joint))
        if on_click is not None:
            self.joints.on_click(lambda event: on_click(self.figure_id, event.instance_index,
                                                        event))
            if self.bones is not None:
                start = self.start

                def bone_click(event):
                    i = event.instance_index
                    on_click(self.figure_id, None if i is None else int(start[i]), event)

                self.bones.on_click(bone_click)
            if self.body is not None:
                def body_click(event):
                    i = event.instance_index
                    on_click(self.figure_id, None if i is None else self.pick_joint(i, event),
                             event)

                self.body.on_click(body_click)
                self.ghost.on_click(body_click)

    def pick_joint(self, i: int, event) -> int:
        """The joint a click on body part ``i`` selects: the joint that turns the part, or the
        part's far joint when the click ray passes close to it (a click on the elbow of the
        upper arm selects the elbow)."""
        j = int(self.shapes.pick[i])
        jp = self._jp
        try:
            o = np.asarray(event.ray_origin, float)
            d = np.asarray(event.ray_direction, float)
            d = d / np.linalg.norm(d)
        except (AttributeError, TypeError, ValueError):
            return j
        kids = np.flatnonzero(self.skeleton.parents == j)
        if not len(kids):
            return j

        def ray_distance(p):
            v = p - o
            return float(np.linalg.norm(v - np.dot(v, d) * d))

        near = min(kids, key=lambda k: ray_distance(jp[k]))
        length = float(np.linalg.norm(jp[near] - jp[j]))
        return int(near) if ray_distance(jp[near]) < min(0.3 * length,
                                                         ray_distance(jp[j])) else j

    def nodes(self) -> dict[str, object]:
        """The figure's scene nodes by part: ``body``, ``ghost``, ``joints``, ``bones``."""
        return {k: h for k, h in (("body", self.body), ("ghost", self.ghost),
                                  ("joints", self.joints), ("bones", self.bones))
                if h is not None}

    def update(self, figure: Figure) -> None:
        points = display_points(figure)
        jp, bp, bq, bs = figure_geometry(figure, self.start, self.end, points)
        self._jp = jp
        if self.body is not None:
            bq_, bp_, _ = body_instances(figure, self.shapes, points)
            for mesh in (self.body, self.ghost):
                mesh.batched_positions = bp_
                mesh.batched_wxyzs = bq_
        self.joints.batched_positions = jp.astype(np.float32)
        if self.bones is not None:
            self.bones.batched_positions = bp.astype(np.float32)
            self.bones.batched_wxyzs = bq.astype(np.float32)
            self.bones.batched_scales = bs.astype(np.float32)

    def remove(self) -> None:
        for handle in self.nodes().values():
            handle.remove()


class ClientDisplay:
    """How one browser draws the figures (one of ``DISPLAYS``): every shared part its display
    does not show is shadowed, for this client only, by an invisible client-scoped frame of the
    same name (viser draws a client's own node of a name instead of the shared one)."""

    def __init__(self, client, display: str = "body"):
        import threading

        self.client = client
        self.display = display
        self._hidden: dict[str, object] = {}  # node name -> the client's invisible stand-in
        self._lock = threading.Lock()

    def apply(self, views, display: str | None = None) -> None:
        """Show ``views`` (``FigureView``s) in ``display`` (default: the current one)."""
        if display is not None and display not in DISPLAYS:
            raise ValueError(f"display must be one of {', '.join(DISPLAYS)}, got {display!r}")
        with self._lock:
            if display is not None:
                self.display = display
            keep = DISPLAY_PARTS[self.display]
            want = {h.name for v in views for part, h in v.nodes().items() if part not in keep}
            for name in set(self._hidden) - want:
                self._hidden.pop(name).remove()
            for name in sorted(want - set(self._hidden)):
                self._hidden[name] = self.client.scene.add_frame(name, show_axes=False,
                                                                 visible=False)

    def hidden(self) -> set[str]:
        """The shared nodes this client does not draw."""
        with self._lock:
            return set(self._hidden)
