"""Building the studio's scene: the default family, figures read from files, each placed
standing on the ground and drawn at human size (``drawing.Placement``).

Used by the server (``app.py``), the command line (``manikin studio FILE...``) and uploads
(``exchange.py``); it knows nothing of viser.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ManikinError
from ..io.formats import FORMATS, STUDIO_FORMATS, Z_UP_TO_Y_UP, load
from .drawing import Placement, WorldPose
from .state import StudioState


class StudioConfigError(ManikinError):
    """The studio cannot start with these settings (e.g. a public bind without a token)."""


def default_family(state: StudioState, spacing: float = 1.2) -> None:
    """The paper's family on the ground: an adult, a child and a dog, side by side along X."""
    try:
        from .. import models
        adult = models.humanoid(stature=1.75, loa=2, age="adult")
        child = models.humanoid(stature=1.2, loa=2, age="child")
        dog = models.dog()
    except (ImportError, AttributeError, OSError) as exc:
        raise StudioConfigError(
            f"the built-in models are not available ({exc}); load files with --no-family"
        ) from None
    for fid, name, sk, x in (("adult", "Adult", adult, -spacing), ("child", "Child", child, 0.0),
                             ("dog", "Dog", dog, spacing)):
        add_on_ground(state, sk, name=name, figure_id=fid, x=x,
                      source={"model": fid})


def add_on_ground(state: StudioState, skeleton, *, x: float, name: str = "",
                  figure_id: str | None = None, clip=None, pose=None,
                  drawing: Placement | None = None, source: dict | None = None):
    """Add a figure standing on the ground (lowest rest point at y = 0) centred at ``x``;
    ``drawing``: its scale and turn (``drawing.Placement``; its offset is replaced)."""
    if pose is None:
        pose = clip.pose(0) if clip is not None else skeleton.rest_pose()
    world = WorldPose.of(skeleton, pose, Placement())
    drawn = (drawing or Placement()).on_ground(np.concatenate([world.positions,
                                                               world.end_sites]), x)
    return state.add_figure(skeleton, name=name, figure_id=figure_id, clip=clip, pose=pose,
                            placement=drawn.offset, display_scale=drawn.scale,
                            display_rotation=drawn.rotation, source=source)


def read_figure_file(path, *, allow_external: bool = True):
    """Parse a file the studio shows as a figure: ``(skeleton, clip, pose, display_rotation)``
    (a BVH and an animated X3D / glTF give their clip and ``pose=None``; a static humanoid its
    pose and no clip; a URDF neither). ``allow_external=False``: a glTF may reference no other
    file (for uploads)."""
    path = Path(path)
    ext = path.suffix.lower()
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file")
    fmt = FORMATS.get(ext)
    if fmt is None or not fmt.studio:
        raise StudioConfigError(f"{path}: cannot load {ext or 'files without an extension'} "
                                f"files (the studio reads {', '.join(STUDIO_FORMATS)})")
    loaded = load(path, allow_external=allow_external)
    clip, rotation, pose = None, (1.0, 0.0, 0.0, 0.0), None
    if fmt.kind == "robot":
        skeleton = loaded
        if skeleton.metadata.get("up", "Z") == "Z":
            rotation = Z_UP_TO_Y_UP
    else:
        clip, skeleton = loaded, loaded.skeleton
        if fmt.kind == "figure" and clip.n_frames == 1:  # a static humanoid: just its pose
            clip, pose = None, clip.pose(0)
    return skeleton, clip, pose, rotation


def load_file_figure(state: StudioState, path, x: float, *, name: str | None = None,
                     source: dict | None = None, allow_external: bool = True):
    """Load a file as a figure (BVH with its animation, URDF); returns ``(figure, note)``.

    The file is parsed completely (once) before anything is added: a file that does not parse
    raises and leaves ``state`` unchanged."""
    path = Path(path)
    skeleton, clip, pose, rotation = read_figure_file(path, allow_external=allow_external)
    return add_scaled(state, skeleton, x, name=name or path.stem, clip=clip, pose=pose,
                      rotation=rotation, label=path.name,
                      source=source if source is not None else {"file": str(path)})


def add_scaled(state: StudioState, skeleton, x: float, *, name: str, label: str, clip=None,
               pose=None, rotation=(1.0, 0.0, 0.0, 0.0), source: dict | None = None):
    """Add a figure on the ground, drawn at human size when it is not in metres (taller than
    3 units; the file's units are kept inside); returns ``(figure, note)``."""
    height = skeleton.height()
    scale, note = 1.0, ""
    if height > 3.0:  # not metres: show it at human size, keep the file's units inside
        scale = 1.7 / height
        note = (f"{label}: {height:.4g} file units tall, drawn at x{scale:.4g} "
                f"(the file's units are kept)")
    fig = add_on_ground(state, skeleton, x=x, name=name, clip=clip, pose=pose,
                        drawing=Placement(scale, rotation), source=source)
    return fig, note
