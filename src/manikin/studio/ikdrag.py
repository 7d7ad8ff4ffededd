"""IK drag: move an end-effector with a translation gizmo and let the chain follow.

One ``IKDrag`` per client (``client.scene``): in *IK drag* mode a translation gizmo sits on the
selected joint (the effector). Every gizmo update is one server-side solve
(``StudioState.solve_ik`` -> ``manikin.solve_ik``) from the current pose towards the gizmo's
position, with the method, precision, sensitivity and chain base chosen in the panel; pinned
effectors are held at the positions they had when the drag started. Small red spheres mark the
pins. While a drag goes on, the body parts of the joints the solve has turned since the drag
started (the chain) are wrapped in orange for the dragging user (``chain``). ``drag()`` is the
handler the gizmo calls, so tests and scripts can drive it directly.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .gizmo import ClientGizmo, remove_quietly
from .scene import body_instances, display_points, figure_radius
from .state import StudioError, StudioState

#: IK methods in the panel: the natural whole-body solve (the default; on figures it does not
#: apply to, such as the dog or a robot, ``dls`` runs instead), then the paper's order
IK_METHODS = ("natural", "vector", "jacobian_transpose", "ccd", "dls", "fabrik")
#: on-screen size (pixels) of the IK target gizmo, whatever the camera distance
IK_GIZMO_PX = 120
#: a joint counts as moved by the drag once it turned by more than this (radians)
CHAIN_MIN_ANGLE = math.radians(0.5)
#: colour and size of the chain's highlight (each body part grown by this factor)
CHAIN_COLOR, CHAIN_GROW = (255, 140, 0), 1.12
#: the paper's precision range (metres; scaled to a figure's own units)
PRECISIONS = ("0.01", "0.001", "0.0001")


@dataclass
class IKSettings:
    method: str = "natural"
    precision: float = 0.001  # metres
    sensitivity: float = 1.0
    base: str | None = None  # None: the whole body
    max_iterations: int | None = None


@dataclass(frozen=True)
class IKReadout:
    """What the last solve did (drawn world coordinates, metres)."""

    effector: str
    target: np.ndarray
    reached: np.ndarray
    error: float
    converged: bool
    iterations: int
    method: str
    milliseconds: float


class IKDrag(ClientGizmo):
    """The IK drag gizmo and pins of one client."""

    def __init__(self, client, state: StudioState, settings: IKSettings | None = None):
        super().__init__(client, state)
        self.settings = settings or IKSettings()
        self.pins: dict[str, set[str]] = {}  # figure id -> pinned effector names
        self.last: IKReadout | None = None
        self.last_error: str | None = None
        self._pin_handles: list = []
        self._hold: dict[str, np.ndarray] | None = None
        self.chain: list[str] = []  # the joints the current drag has turned, root first
        self._chain_handle = None
        self._start_rotations: np.ndarray | None = None

    # ---- the solve (the gizmo's server-side handler) --------------------------------------
    def drag(self, figure_id: str, joint: int | str, phase: str, target_world):
        """One drag event: ``target_world`` the gizmo's position (drawn world, metres).
        Returns the ``IKResult``."""
        fig = self.state.figure(figure_id)
        sk = fig.skeleton
        j = sk.index(joint) if isinstance(joint, str) else int(joint)
        if j == 0:
            raise StudioError("IK drag: pick a joint below the root (the root is moved by its "
                              "position)")
        effector = sk.names[j]
        if phase == "start" or self._hold is None or self._hold.get("") != (figure_id, j):
            wp = fig.world_pose.positions
            hold = {}
            for name in self.pins.get(figure_id, ()):
                if name in sk and name != effector:
                    hold[name] = wp[sk.index(name)].copy()
            self._hold = {"": (figure_id, j), **hold}
            self._start_rotations = fig.pose.rotations.copy()
        targets = {effector: fig.drawing.to_figure(target_world)}
        targets.update({k: v for k, v in self._hold.items() if k})
        s = self.settings
        method = s.method
        if method == "natural":
            from ..ik.solve import default_method

            method = default_method(sk)  # "dls" where the natural solve does not apply
        t0 = time.perf_counter()
        result = self.state.solve_ik(figure_id, targets, method=method,
                                     tolerance=s.precision / fig.drawing.scale,
                                     sensitivity=s.sensitivity, base=s.base,
                                     max_iterations=s.max_iterations)
        ms = (time.perf_counter() - t0) * 1e3
        reached = fig.drawing.to_world(result.positions[0])
        err = float(result.position_errors[0]) * fig.drawing.scale
        iterations = int(result.iterations)
        last = self.last
        if iterations == 0 and last is not None and last.effector == effector and \
                phase != "start":
            iterations, ms = last.iterations, last.milliseconds  # already there: keep the
            # count of the solve that got there, not the "0 iterations" of the last event
        self.last = IKReadout(effector, np.array(target_world, dtype=float), reached, err,
                              bool(result.converged), iterations, method, ms)
        self.last_error = None
        if phase == "end":
            self._hold = None
        return result

    # ---- the chain ------------------------------------------------------------------------
    def moved_joints(self, fig) -> np.ndarray:
        """Indices of the joints whose rotation the current drag has changed."""
        start = self._start_rotations
        if start is None or len(start) != len(fig.pose.rotations):
            return np.zeros(0, dtype=int)
        dots = np.abs(np.sum(start * fig.pose.rotations, axis=1))
        return np.flatnonzero(2.0 * np.arccos(np.clip(dots, 0.0, 1.0)) > CHAIN_MIN_ANGLE)

    def show_chain(self, fig) -> None:
        """Wrap the body parts turned by the joints the drag moved in ``fig`` (its current
        state) in orange, in this client's scene (``None``: the drag ended, hide it)."""
        from .body import body_shapes

        moved = self.moved_joints(fig) if fig is not None else np.zeros(0, dtype=int)
        self.chain = [fig.skeleton.names[j] for j in moved] if fig is not None else []
        parts = np.zeros(0, dtype=int)
        if len(moved):
            shapes = body_shapes(fig.skeleton)
            parts = np.flatnonzero(np.isin(shapes.joint, moved))
        if not len(parts):
            if self._chain_handle is not None:
                self._chain_handle.remove()
                self._chain_handle = None
            return
        from .scene import BODY_SPHERE

        q, p, sc = body_instances(fig, shapes)
        q, p, sc = q[parts], p[parts], sc[parts] * CHAIN_GROW
        h = self._chain_handle
        if h is not None and len(h.batched_positions) == len(parts):
            h.batched_positions, h.batched_wxyzs, h.batched_scales = p, q, sc
            return
        if h is not None:
            h.remove()
        verts, faces = BODY_SPHERE
        self._chain_handle = self.client.scene.add_batched_meshes_simple(
            "/manikin_ik_chain", verts, faces, q, p, batched_scales=sc,
            batched_colors=CHAIN_COLOR, opacity=0.55, lod="off", cast_shadow=False,
            receive_shadow=False)

    # ---- the gizmo --------------------------------------------------------------------------
    def hide(self) -> None:
        with self._lock:
            self._hide_handle()
            self._show_pins(None)

    def follow(self, force: bool = False) -> None:
        sel = self.state.selection(self.client.client_id)
        with self._lock:
            if sel is None:
                self._hide_handle()
                self._show_pins(None)
                return
            try:
                fig = self.state.figure(sel.figure_id)
            except StudioError:
                return
            self._show_pins(fig)
            if self._dragging and not force and self._target == (sel.figure_id, sel.joint):
                return  # the user holds the target: do not fight the pointer
            jp, _, _ = display_points(fig)
            self._show_controls(fig.id, jp[sel.joint], name="/manikin_ik_target",
                                scale=IK_GIZMO_PX, disable_rotations=True)
            self._target = (sel.figure_id, sel.joint)

    def _show_pins(self, fig) -> None:  # caller holds the lock
        names = sorted(self.pins.get(fig.id, ())) if fig is not None else []
        names = [n for n in names if n in fig.skeleton] if fig is not None else []
        while len(self._pin_handles) > len(names):
            self._pin_handles.pop().remove()
        if not names:
            return
        jp, _, _ = display_points(fig)
        r = 1.4 * figure_radius(fig)
        for i, name in enumerate(names):
            pos = jp[fig.skeleton.index(name)]
            if i < len(self._pin_handles):
                self._pin_handles[i].position = pos
            else:
                self._pin_handles.append(self.client.scene.add_icosphere(
                    f"/manikin_pins/{i}", radius=r, color=(220, 30, 30), opacity=0.6,
                    position=pos, cast_shadow=False, receive_shadow=False))

    async def _on_update(self, event) -> None:
        if event.client is None or self._target is None:
            return
        fid, j = self._target
        cid = self.client.client_id
        if event.phase == "start":
            try:
                fig = self.state.figure(fid)
                self._drag_started(f"IK drag {fig.skeleton.names[j]} of {fig.name}")
            except StudioError:
                self._dragging = True
        try:
            with self.state.acting(cid):
                # a copy: viser changes the handle's array in place afterwards
                self.drag(fid, j, event.phase, np.array(event.target.position, dtype=float))
        except Exception as exc:  # shown in the panel; the pose is unchanged
            self.last_error = str(exc)
        try:
            self.show_chain(None if event.phase == "end" else self.state.figure(fid))
        except StudioError:
            self.show_chain(None)
        if event.phase == "end":
            self._drag_ended()

    def remove(self) -> None:
        with self._lock:
            remove_quietly(self._chain_handle, *self._pin_handles)
            self._chain_handle = None
            self._pin_handles = []
        super().remove()
