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
#: how figures are drawn: the body (ellipsoids, small joint dots), the skeleton (joint spheres
#: and bone sticks), or both (the body see-through over the skeleton)
DISPLAYS = ("body", "skeleton", "both")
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
    the joints' drawn world rotations ``(J, 4)`` (``display_rotation`` included)."""
    from ..kinematics import end_site_positions

    wr, wp = figure.world()
    if len(figure.skeleton.end_site_names):
        ep = end_site_positions(figure.skeleton, wr, wp)
    else:
        ep = np.zeros((0, 3))
    from ..rotations.quaternion import quat_apply, quat_multiply

    s, off, d = figure.display_scale, figure.placement, figure.display_rotation
    if d[0] < 1.0 - 1e-15:
        wp, wr = quat_apply(d, wp), quat_multiply(d, wr)
        ep = quat_apply(d, ep) if len(ep) else ep
    return wp * s + off, ep * s + off, wr


def figure_radius(figure: Figure) -> float:
    """Joint sphere radius (metres) for a figure: a fixed fraction of its drawn height."""
    h = figure.skeleton.height() * figure.display_scale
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


def body_instances(shapes, figure: Figure, points=None):
    """Body instances ``(wxyz, positions, scales)`` of ``shapes`` (``body.body_shapes``) in
    drawn world coordinates: the drawn joint frames already hold the display turn, so only the
    scale is applied here."""
    from ..rotations.quaternion import quat_apply, quat_multiply

    jp, _, wr = display_points(figure) if points is None else points
    sh, s = shapes, figure.display_scale
    r = wr[sh.joint]
    pos = jp[sh.joint] + quat_apply(r, sh.offset * s)
    return (quat_multiply(r, sh.rotation).astype(np.float32), pos.astype(np.float32),
            (sh.semi * s).astype(np.float32))


class FigureView:
    """The viser nodes of one figure: ``/figures/<id>/joints`` and ``/figures/<id>/bones``."""

    def __init__(self, scene, figure: Figure, on_click=None, on_drag=None,
                 display: str = "body"):
        from .body import body_shapes

        self.figure_id = figure.id
        self.skeleton = figure.skeleton
        self.scene = scene
        self.display = display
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
            batched_scales=np.full(J, self.radius * self._joint_scale()),
            batched_colors=figure.color, lod="off", cast_shadow=False, receive_shadow=False,
            visible=display != "body")  # inside the body anyway: clicks on it pick joints
        self.body = None
        if len(self.shapes.joint):
            bq_, bp_, bs_ = self._body(figure, points)
            bverts, bfaces = BODY_SPHERE
            skin = figure.color
            self.body = scene.add_batched_meshes_simple(
                f"{base}/body", bverts, bfaces, bq_, bp_, batched_scales=bs_,
                batched_colors=skin, lod="off", cast_shadow=False, receive_shadow=False,
                opacity=0.45 if display == "both" else None, visible=display != "skeleton")
        cverts, cfaces = CYLINDER
        self.bones = None
        if len(bp):
            shade = tuple(int(0.85 * c + 0.15 * 255) for c in figure.color)
            self.bones = scene.add_batched_meshes_simple(
                f"{base}/bones", cverts, cfaces, bq, bp, batched_scales=bs,
                batched_colors=shade, lod="off", cast_shadow=False, receive_shadow=False,
                visible=display != "body")
        if on_drag is not None:
            async def joint_drag(event):
                on_drag(self.figure_id, event.instance_index, event)

            self.joints.on_drag(joint_drag)
            if self.body is not None:
                kids = {}
                for k in range(1, len(self.skeleton.names)):
                    kids.setdefault(int(self.skeleton.parents[k]), k)
                child = [kids.get(int(j)) for j in self.shapes.joint]

                async def body_drag(event):  # dragging a body part turns its joint
                    i = event.instance_index
                    if i is not None and child[i] is not None:
                        on_drag(self.figure_id, child[i], event)

                self.body.on_drag(body_drag)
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

    def _joint_scale(self) -> float:
        return 0.6 if self.display == "body" else 1.0

    def _body(self, figure: Figure, points):
        return body_instances(self.shapes, figure, points)

    def set_display(self, display: str) -> None:
        if display not in DISPLAYS:
            raise ValueError(f"display must be one of {', '.join(DISPLAYS)}, got {display!r}")
        if display == self.display:
            return
        self.display = display
        if self.body is not None:
            self.body.visible = display != "skeleton"
            self.body.opacity = 0.45 if display == "both" else None
        if self.bones is not None:
            self.bones.visible = display != "body"
        self.joints.visible = display != "body"
        self.joints.batched_scales = np.full(len(self.skeleton.names),
                                             self.radius * self._joint_scale(), np.float32)

    def update(self, figure: Figure) -> None:
        points = display_points(figure)
        jp, bp, bq, bs = figure_geometry(figure, self.start, self.end, points)
        self._jp = jp
        if self.body is not None:
            bq_, bp_, _ = self._body(figure, points)
            self.body.batched_positions = bp_
            self.body.batched_wxyzs = bq_
        self.joints.batched_positions = jp.astype(np.float32)
        if self.bones is not None:
            self.bones.batched_positions = bp.astype(np.float32)
            self.bones.batched_wxyzs = bq.astype(np.float32)
            self.bones.batched_scales = bs.astype(np.float32)

    def remove(self) -> None:
        if self.body is not None:
            self.body.remove()
        self.joints.remove()
        if self.bones is not None:
            self.bones.remove()
