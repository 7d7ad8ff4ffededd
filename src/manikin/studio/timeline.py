"""The studio's timeline: the selected joint's angle curves as a uPlot chart, keys selected,
moved and deleted beside it, onion skins, and each figure's own playback.

Pure parts (testable without a browser): ``joint_curves`` (a joint's DOF angles in degrees
over the clip, sampled with the figure's interpolation method through ``Clip.sample``),
``plot_data`` (the chart's x array and series: curves, a vertical line at each key, the
selected key and the playhead), ``neighbour_keys`` and ``ghost_geometry`` (the onion skins),
``Player.advance`` (every playing figure moves on by the elapsed time).

viser's charts are not editors: keys are picked in a dropdown and moved by typing a time, not
dragged on the chart. Every key edit is one ``StudioState`` command, hence one undo step.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import replace

import numpy as np

from ..errors import ManikinError
from ..skeleton import Pose
from .keyframes import KEY_EPS
from .names import friendly_name
from .state import Figure, StudioError

#: samples of a curve across the timeline (plus two at each key, the selected key and now)
CURVE_SAMPLES = 240
#: at most this many frames of a loaded clip are plotted (evenly picked)
CLIP_SAMPLES = 400
#: curve colours by DOF (X red, Y green, Z blue, like the rings)
CURVE_COLORS = ("#d9453b", "#2f9e44", "#1c6fd1")
KEY_COLOR, SELECTED_COLOR, NOW_COLOR = "#7a7a7a", "#e8a200", "#222222"
#: onion-skin ghosts: the previous key's pose pink, the next key's lime (hues no figure has)
GHOST_COLORS = {"previous": (230, 60, 170), "next": (120, 200, 40)}
GHOST_OPACITY = 0.4
#: ghost ellipsoids are this much smaller than the body's, so a ghost hides inside the figure
#: where the key's pose is the current one (no flicker of coinciding surfaces)
GHOST_INSET = 0.97
#: while a figure plays, its chart is pushed at most this often per browser (seconds)
PLOT_INTERVAL = 0.1
_NO_KEY = "(no keys)"


# ---- pure functions -------------------------------------------------------------------------
def neighbour_keys(keys, t: float):
    """``(previous, next)``: the last key before ``t`` and the first after it (``None`` where
    there is none); a key at ``t`` itself is neither."""
    prev = [k for k in keys if k.time < t - KEY_EPS]
    nxt = [k for k in keys if k.time > t + KEY_EPS]
    return (max(prev, key=lambda k: k.time) if prev else None,
            min(nxt, key=lambda k: k.time) if nxt else None)


def dof_labels(skeleton, joint: int) -> list[str]:
    from .posing import joint_dofs

    return [d.label for d in joint_dofs(skeleton, joint)]


def joint_curves(fig: Figure, joint: int, clip=None, times=None):
    """The DOF angles of ``joint`` over the timeline: ``(times (N,), degrees (N, D))``.

    With ``clip`` (the figure's keyed ``manikin.animation.Clip``) the curves are
    ``clip.sample(times)`` decomposed into the joint's DOF (``posing``), so they follow the
    interpolation method; without it, the frames of the figure's loaded clip. Angles are
    unwrapped along time (no jump at ±180°). ``times`` default: ``CURVE_SAMPLES`` across the
    duration."""
    from .posing import angles_from_rotations, joint_dofs

    sk = fig.skeleton
    n = len(joint_dofs(sk, joint))
    if clip is not None:
        if times is None:
            times = np.linspace(0.0, float(fig.duration), CURVE_SAMPLES)
        times = np.asarray(times, dtype=np.float64)
        rot = np.asarray(clip.sample_arrays(times, sk)[0])[:, joint]
    elif fig.clip is not None:
        m = fig.clip
        idx = np.unique(np.linspace(0, m.n_frames - 1, min(m.n_frames, CLIP_SAMPLES))
                        .round().astype(np.int64))
        times = idx * float(m.frame_time)
        rot = np.asarray(m.rotations)[idx, joint]
    else:
        raise StudioError(f"figure {fig.name!r} has no keys or clip to plot")
    if n == 0 or len(times) == 0:
        return times, np.zeros((len(times), 0))
    prev = np.tile(fig.angles[joint], (len(times), 1))
    angles = angles_from_rotations(sk, np.full(len(times), joint), rot, prev)[:, :n]
    return times, np.degrees(np.unwrap(angles, axis=0))


def clip_time(fig: Figure) -> float:
    """Where the figure is on its timeline (seconds): its time with keys, else its clip
    frame's time."""
    if not fig.keys and fig.clip is not None:
        return fig.frame * float(fig.clip.frame_time)
    return float(fig.time)


def _steps(x: np.ndarray, marks, low: float, high: float) -> np.ndarray:
    """A series at ``low`` or ``high`` (both outside the drawn y range) that flips at each time
    in ``marks``: drawn, it is a vertical line at each mark (x holds every mark twice)."""
    marks = np.sort(np.asarray(list(marks), dtype=np.float64))
    last = np.searchsorted(x, marks, side="right") - 1  # the mark's last occurrence in x
    flips = np.searchsorted(np.sort(last), np.arange(len(x)), side="right")
    return np.where(flips % 2 == 1, high, low)


def plot_data(times, degrees, labels, key_times, selected: float | None, now: float):
    """The chart's ``(data, series, y_range)``: ``data`` is the x array (seconds, ascending:
    the curve samples, each key time, the selected key and ``now`` twice) and one array per
    series: the DOF curves (degrees, linearly resampled at the added times), then vertical
    lines at the keys, at the selected key and at ``now``. Those lines are step series
    between values beyond ``y_range``, so the chart (whose y scale is fixed to ``y_range``)
    shows only their vertical parts."""
    times = np.asarray(times, dtype=np.float64)
    degrees = np.asarray(degrees, dtype=np.float64).reshape(len(times), -1)
    key_times = [float(t) for t in key_times]
    extra = key_times * 2 + [float(now)] * 2
    if selected is not None:
        extra += [float(selected)] * 2
    x = np.sort(np.concatenate([times, np.asarray(extra, dtype=np.float64)]))
    curves = [np.interp(x, times, degrees[:, d]) for d in range(degrees.shape[1])]
    if curves:
        lo = float(min(c.min() for c in curves))
        hi = float(max(c.max() for c in curves))
    else:
        lo = hi = 0.0
    pad = max(5.0, 0.08 * (hi - lo))
    y_range = (math.floor(lo - pad), math.ceil(hi + pad))
    low, high = y_range[0] - 1e4, y_range[1] + 1e4
    data = [x, *curves, _steps(x, key_times, low, high)]
    series = [{"label": "time (s)"}]
    for d, name in enumerate(labels[:len(curves)]):
        series.append({"label": f"{name} (°)", "stroke": CURVE_COLORS[d % 3], "width": 2,
                       "points": {"show": False}})
    series.append({"label": "keys", "stroke": KEY_COLOR, "width": 1.5, "dash": (5.0, 3.0),
                   "points": {"show": False}, "auto": False})
    if selected is not None:
        data.append(_steps(x, [selected], low, high))
        series.append({"label": "selected key", "stroke": SELECTED_COLOR, "width": 3,
                       "points": {"show": False}, "auto": False})
    data.append(_steps(x, [now], low, high))
    series.append({"label": "now", "stroke": NOW_COLOR, "width": 1.5,
                   "points": {"show": False}, "auto": False})
    return tuple(data), tuple(series), y_range


def ghost_geometry(fig: Figure, key, shapes=None):
    """``fig`` posed as ``key``, as instances ``(positions (N, 3), wxyz (N, 4), scales
    (N, 3))`` in drawn world coordinates: the body's ellipsoids (``shapes``, from
    ``body.body_shapes``), or without shapes the skeleton's bones as thin cylinders."""
    from .scene import body_instances, figure_geometry

    posed = replace(fig, pose=Pose(key.rotations, key.root_position, fig.pose.translations))
    if shapes is not None and len(shapes.joint):  # a little inside: only what moved shows
        q, p, s = body_instances(posed, shapes)
        return p, q, s * np.float32(GHOST_INSET)
    _, bp, bq, bs = figure_geometry(posed)
    return bp.astype(np.float32), bq.astype(np.float32), bs.astype(np.float32)


class Player:
    """Advances every playing figure (``StudioState.playing``) by the elapsed time, each on its
    own clock: keys by ``set_time`` (stopping at the end unless the figure loops), a loaded
    clip by whole frames (wrapping)."""

    def __init__(self, state):
        self.state = state
        self._carry: dict[str, float] = {}  # clip figures: time not yet a whole frame

    def advance(self, dt: float) -> None:
        st = self.state
        for fid in sorted(st.playing()):
            try:
                fig = st.figure(fid)
                if fig.keys:
                    t = fig.time + dt
                    if t >= fig.duration and not fig.loop:
                        st.set_time(fid, fig.duration)
                        st.set_playing(fid, False)
                    else:
                        st.set_time(fid, t)
                elif fig.clip is not None:
                    carry = self._carry.get(fid, 0.0) + dt
                    frames = int(carry / fig.clip.frame_time)
                    self._carry[fid] = carry - frames * fig.clip.frame_time
                    if frames:
                        st.set_frame(fid, fig.frame + frames)
                else:
                    st.set_playing(fid, False)
            except ManikinError:
                try:
                    st.set_playing(fid, False)
                except ManikinError:  # removed meanwhile
                    pass


def play(state, figure_id: str, on: bool = True) -> None:
    """Start (from the start when a non-looping keyed figure is at its end) or stop a
    figure's playback."""
    fig = state.figure(figure_id)
    if on and fig.keys and not fig.loop and fig.time >= fig.duration - 1e-9:
        state.set_time(figure_id, 0.0)
    state.set_playing(figure_id, on)


def play_all(state, on: bool = True) -> list[str]:
    """Start (or stop) every figure that has keys or a clip and that the acting user may move;
    returns the ids changed."""
    done = []
    for fig in state.figures():
        if not fig.keys and fig.clip is None:
            continue
        try:
            play(state, fig.id, on)
            done.append(fig.id)
        except StudioError:  # someone else's avatar
            pass
    return done


# ---- onion skins: shared scene nodes ---------------------------------------------------------
class OnionSkins:
    """Ghosts of every figure with onion skins on (``StudioState.onion``): one batched
    see-through mesh per ghost (previous and next key) of the body's ellipsoids (bones for a
    figure without body shapes), redrawn only when the key it shows changes."""

    def __init__(self, scene):
        self.scene = scene
        self.nodes: dict[tuple[str, str], tuple] = {}  # (figure, which) -> (handle, sig)

    def update(self, state, figures: dict) -> None:
        from .body import body_shapes

        want = {}
        for fid, fig in figures.items():
            if fig.keys and state.onion(fid):
                prev, nxt = neighbour_keys(fig.keys, fig.time)
                for which, key in (("previous", prev), ("next", nxt)):
                    if key is not None:
                        want[(fid, which)] = (fig, key)
        for name in [n for n in self.nodes if n not in want]:
            self.nodes.pop(name)[0].remove()
        for (fid, which), (fig, key) in want.items():
            sig = (key, fig.skeleton, fig.drawing.key())
            node = self.nodes.get((fid, which))
            if node is not None and node[1][0] is sig[0] and node[1][1] is sig[1] \
                    and node[1][2:] == sig[2:]:
                continue
            shapes = body_shapes(fig.skeleton)
            bp, bq, bs = ghost_geometry(fig, key, shapes)
            if node is not None and node[1][1] is fig.skeleton:
                handle = node[0]
                handle.batched_positions, handle.batched_wxyzs = bp, bq
                handle.batched_scales = bs
            else:
                if node is not None:
                    node[0].remove()
                from .scene import BODY_SPHERE, CYLINDER

                verts, faces = BODY_SPHERE if len(shapes.joint) else CYLINDER
                handle = self.scene.add_batched_meshes_simple(
                    f"/onion/{fid}/{which}", verts, faces, bq, bp,
                    batched_scales=bs, batched_colors=GHOST_COLORS[which],
                    opacity=GHOST_OPACITY, lod="off", cast_shadow=False,
                    receive_shadow=False)
            self.nodes[(fid, which)] = (handle, sig)

    def remove(self) -> None:
        for handle, _ in self.nodes.values():
            handle.remove()
        self.nodes.clear()


# ---- the panel ------------------------------------------------------------------------------
class TimelinePanel:
    """The *Timeline* folder of one browser's panel (``ClientSession``): time, the chart,
    keys (set, pick, move, delete), interpolation, length, loop, onion skins, play / pause of
    the selected figure, play all / pause all."""

    def __init__(self, session, gui):
        from .keyframes import METHODS

        self.session = session
        self.state = session.state
        self.selected_key: float | None = None  # this user's picked key (its time)
        self._plot_sig = None
        self._curves = None  # (signature, times, degrees, labels)
        self._pushed = 0.0
        self._shown_key: float | None = None  # the key whose time the number box shows
        with gui.add_folder("Timeline", expand_by_default=True):
            self.time_slider = gui.add_slider("Time (s)", 0.0, 2.0, 0.01, 0.0)
            self.plot = gui.add_uplot(
                (np.zeros(2), np.zeros(2)), ({"label": "time (s)"}, {"label": "-"}),
                title="keys and angles", aspect=1.4, legend={"show": True, "live": False},
                scales={"x": {"time": False}})
            self.keys_md = gui.add_markdown("no keys")
            self.play_btn = gui.add_button("Play", icon="player-play")
            self.set_key_btn = gui.add_button("Set key")
            self.key_dd = gui.add_dropdown("Key", [_NO_KEY], initial_value=_NO_KEY)
            self.key_time = gui.add_number("Key time (s)", 0.0, min=0.0, step=0.01)
            self.move_key_btn = gui.add_button("Move key")
            self.delete_key_btn = gui.add_button("Delete key")
            self.interp_dd = gui.add_dropdown("Interpolation", METHODS, initial_value="slerp")
            self.length_num = gui.add_number("Length (s)", 2.0, min=0.1, step=0.1)
            self.loop_cb = gui.add_checkbox("Loop", initial_value=False)
            self.onion_cb = gui.add_checkbox("Onion skins", initial_value=False)
            self.play_all_btn = gui.add_button("Play all", icon="player-play")
            self.pause_all_btn = gui.add_button("Pause all", icon="player-pause")
        self.time_slider.on_update(self._on_time)
        self.play_btn.on_click(lambda e: self.toggle_play())
        self.set_key_btn.on_click(lambda e: self.set_key())
        self.key_dd.on_update(self._on_key_picked)
        self.move_key_btn.on_click(lambda e: self.move_key(self.key_time.value))
        self.delete_key_btn.on_click(lambda e: self.delete_key())
        self.interp_dd.on_update(self._on_interp)
        self.length_num.on_update(self._on_length)
        self.loop_cb.on_update(self._on_loop)
        self.onion_cb.on_update(self._on_onion)
        self.play_all_btn.on_click(lambda e: self._do(play_all, self.state, True))
        self.pause_all_btn.on_click(lambda e: self._do(play_all, self.state, False))

    # ---- commands -------
    def _fid(self):
        return self.session._selected_figure_id()

    def _do(self, command, *args):
        return self.session._do(command, *args)

    def set_key(self):
        fid = self._fid()
        t = None if fid is None else self._do(self.state.set_key, fid)
        if t is not None:
            self.selected_key = t
        return t

    def delete_key(self):
        """Delete the picked key (else the one at the current time)."""
        fid = self._fid()
        if fid is None:
            return None
        t = self.selected_key
        done = self._do(self.state.delete_key, fid, t)
        if done is not None:
            self.selected_key = None
        return done

    def move_key(self, new_time):
        fid = self._fid()
        if fid is None or self.selected_key is None:
            self.session.notify("Not changed", "pick a key first", error=True)
            return None
        try:
            new_time = float(new_time)
        except (TypeError, ValueError):
            self.session.notify("Not changed", f"not a time: {new_time!r}", error=True)
            return None
        t = self._do(self.state.move_key, fid, self.selected_key, new_time)
        if t is not None:
            self.selected_key = t
        return t

    def pick_key(self, t: float | None) -> None:
        """Pick the key at ``t`` (this user only) and move the time there."""
        self.selected_key = t
        fid = self._fid()
        if fid is not None and t is not None:
            self._do(self.state.set_time, fid, t)
        self.session.refresh()

    def scrub(self, t: float):
        fid = self._fid()
        return None if fid is None else self._do(self.state.set_time, fid, float(t))

    def toggle_play(self):
        fid = self._fid()
        if fid is None:
            return None
        return self._do(play, self.state, fid, fid not in self.state.playing())

    def _on_time(self, event) -> None:
        if event.client is not None:
            self.scrub(float(self.time_slider.value))

    def _on_key_picked(self, event) -> None:
        if event.client is None or self.key_dd.value == _NO_KEY:
            return
        fid = self._fid()
        if fid is None:
            return
        i = list(self.key_dd.options).index(self.key_dd.value)
        keys = self.state.figure(fid).keys
        if i < len(keys):
            self.pick_key(keys[i].time)

    def _on_interp(self, event) -> None:
        fid = self._fid()
        if event.client is not None and fid is not None:
            self._do(self.state.set_interpolation, fid, self.interp_dd.value)

    def _on_length(self, event) -> None:
        fid = self._fid()
        if event.client is not None and fid is not None:
            try:
                self._do(self.state.set_duration, fid, float(self.length_num.value))
            except (TypeError, ValueError):
                pass

    def _on_loop(self, event) -> None:
        fid = self._fid()
        if event.client is not None and fid is not None:
            self._do(self.state.set_loop, fid, bool(self.loop_cb.value))

    def _on_onion(self, event) -> None:
        fid = self._fid()
        if event.client is not None and fid is not None:
            self._do(self.state.set_onion, fid, bool(self.onion_cb.value))

    # ---- showing the state -------
    def refresh(self, fig, joint: int) -> None:
        d = float(fig.duration)
        if abs(float(self.time_slider.max) - d) > 1e-9:
            self.time_slider.max = d
        if abs(float(self.time_slider.value) - fig.time) > 1e-6:
            self.time_slider.value = round(fig.time, 4)
        times = [k.time for k in fig.keys]
        if self.selected_key is not None and not any(
                abs(t - self.selected_key) <= KEY_EPS for t in times):
            self.selected_key = None
        if self.selected_key is None and times:  # default: the key nearest the time
            self.selected_key = min(times, key=lambda t: abs(t - fig.time))
        options = [f"key {i + 1} at {t:.2f} s" for i, t in enumerate(times)] or [_NO_KEY]
        if tuple(self.key_dd.options) != tuple(options):
            self.key_dd.options = options
        want = _NO_KEY if not times else options[
            min(range(len(times)), key=lambda i: abs(times[i] - self.selected_key))]
        if self.key_dd.value != want:
            self.key_dd.value = want
        if self.selected_key != self._shown_key:
            self._shown_key = self.selected_key
            if self.selected_key is not None:
                self.key_time.value = round(self.selected_key, 4)
        playing = fig.id in self.state.playing()
        label, icon = ("Pause", "player-pause") if playing else ("Play", "player-play")
        if self.play_btn.label != label:
            self.play_btn.label = label
            self.play_btn.icon = icon
        text = ("keys at " + ", ".join(f"{t:.2f}" for t in times) + " s" if times else
                "no keys" + (" (the chart shows the loaded clip)" if fig.clip is not None
                             else ": set one to see the curves"))
        if self.keys_md.content != text:
            self.keys_md.content = text
        if self.interp_dd.value != fig.interpolation:
            self.interp_dd.value = fig.interpolation
        if bool(self.loop_cb.value) != fig.loop:
            self.loop_cb.value = fig.loop
        if bool(self.onion_cb.value) != self.state.onion(fig.id):
            self.onion_cb.value = self.state.onion(fig.id)
        if self.length_num.value is None or abs(float(self.length_num.value) - d) > 1e-9:
            self.length_num.value = round(d, 4)
        self._refresh_plot(fig, joint, playing)

    def _refresh_plot(self, fig, joint: int, playing: bool) -> None:
        now = clip_time(fig)
        sig = (fig.id, joint, fig.keys, fig.interpolation, fig.loop, fig.duration, now,
               self.selected_key)
        if sig == self._plot_sig:
            return
        if playing and _time.monotonic() - self._pushed < PLOT_INTERVAL and \
                self._plot_sig is not None and self._plot_sig[:6] == sig[:6]:
            return
        if not fig.keys and fig.clip is None:
            self.plot.visible = False
            self._plot_sig = sig
            return
        curve_sig = sig[:6] + ((fig.clip.n_frames,) if fig.clip is not None else ())
        if self._curves is None or self._curves[0] != curve_sig:
            try:
                clip = self.state.keyed_clip(fig.id)
            except StudioError:  # removed meanwhile (by another user, an undo): the next
                return           # refresh shows what is there
            times, degrees = joint_curves(fig, joint, clip)
            self._curves = (curve_sig, times, degrees, dof_labels(fig.skeleton, joint))
        _, times, degrees, labels = self._curves
        end = float(fig.duration) if fig.keys else float(times[-1])
        data, series, y_range = plot_data(times, degrees, labels, [k.time for k in fig.keys],
                                          self.selected_key, now)
        title = f"{friendly_name(fig.skeleton.names[joint])}: angles (°) over time (s)"
        if tuple(s.get("label") for s in self.plot.series) != tuple(s["label"] for s in series):
            self.plot.series = series
        pad = 0.02 * max(end, 1e-3)  # the lines at the first and last key stay inside
        scales = {"x": {"time": False, "range": (-pad, max(end, 1e-3) + pad)},
                  "y": {"range": y_range}}
        if self.plot.scales != scales:
            self.plot.scales = scales
        if self.plot.title != title:
            self.plot.title = title
        self.plot.data = data
        if not self.plot.visible:
            self.plot.visible = True
        self._plot_sig = sig
        self._pushed = _time.monotonic()
