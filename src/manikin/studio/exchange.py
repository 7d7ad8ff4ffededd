"""Export a figure's animation as a file, and import an uploaded file as a figure.

Export: the figure's keyframes baked by ``Clip.bake`` (else its loaded clip, else its current
pose as one frame) written by ``manikin.io.formats.save`` (BVH, glTF / GLB, X3D, X3DV, WRL by
extension) and returned as bytes for ``client.send_file_download``.

Import: an uploaded file's bytes are parsed as data by the same readers as the command line
(``app.load_file_figure``); a file that does not parse raises a ``ManikinError`` carrying the
parser's message (with the upload's name instead of the temporary path) and adds nothing.
An uploaded glTF may reference no file (``allow_external=False``: data URIs and the GLB BIN
chunk only), so an upload cannot read the server's disk.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np

from ..errors import ManikinError, ParseError
from ..motion import Motion
from .state import StudioError, StudioState

#: export formats offered in the panel: label -> file extension
EXPORT_FORMATS = {"BVH": ".bvh", "glTF": ".gltf", "GLB": ".glb", "X3D": ".x3d"}
#: extensions an upload may have
IMPORT_EXTENSIONS = (".bvh", ".x3d", ".x3dv", ".wrl", ".gltf", ".glb", ".urdf")
#: the largest upload accepted (bytes)
MAX_UPLOAD = 64 * 1024 * 1024


def figure_motion(state: StudioState, figure_id: str, fps: float = 30.0) -> Motion:
    """The figure's animation as a ``Motion`` (keys baked at ``fps``, else its clip, else its
    pose as one frame)."""
    fig = state.figure(figure_id)
    clip = state.keyed_clip(figure_id)
    if clip is not None:
        if len(fig.keys) == 1:
            p = fig.keys[0]
            return Motion(fig.skeleton, p.rotations[None], p.root_position[None], None,
                          1.0 / fps, name=fig.name)
        return clip.bake(fig.skeleton, fps=fps)
    if fig.clip is not None:
        return fig.clip
    p = fig.pose
    tr = None if p.translations is None else np.asarray(p.translations)[None]
    return Motion(fig.skeleton, p.rotations[None], p.root_position[None], tr, 1.0 / fps,
                  name=fig.name)


def safe_stem(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(str(name)).stem).strip("._") or "figure"
    return stem[:64]


def export_bytes(state: StudioState, figure_id: str, fmt: str, fps: float = 30.0,
                 workdir=None) -> tuple[str, bytes]:
    """``(file name, content)`` of the figure's animation in format ``fmt`` (a key of
    ``EXPORT_FORMATS``). ``workdir``: where the writer's temporary file goes (a project's
    folder; default the system's temporary folder); it is removed afterwards."""
    from ..io.formats import save

    if fmt not in EXPORT_FORMATS:
        raise StudioError(f"unknown export format {fmt!r}; formats: "
                          f"{', '.join(EXPORT_FORMATS)}")
    fig = state.figure(figure_id)
    motion = figure_motion(state, figure_id, fps)
    name = safe_stem(fig.name or fig.id) + EXPORT_FORMATS[fmt]
    if workdir is not None:
        Path(workdir).mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=workdir, prefix=".export-") as tmp:
        path = Path(tmp) / name
        save(motion, path)
        return name, path.read_bytes()


def import_upload(state: StudioState, filename: str, content: bytes, x: float = 0.0,
                  workdir=None):
    """Parse an uploaded file and add it as a figure; returns ``(figure, note)``.

    Raises ``ManikinError`` (nothing added) for a file that does not parse, naming the upload.
    """
    from .app import load_file_figure

    base = Path(str(filename)).name
    ext = Path(base).suffix.lower()
    if ext not in IMPORT_EXTENSIONS:
        raise StudioError(f"{base}: cannot import {ext or 'files without an extension'} files "
                          f"(the studio reads {', '.join(IMPORT_EXTENSIONS)})")
    if len(content) > MAX_UPLOAD:
        raise StudioError(f"{base}: {len(content)} bytes is more than the "
                          f"{MAX_UPLOAD // 2**20} MB an upload may have")
    stem = safe_stem(base)
    if workdir is not None:
        Path(workdir).mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=workdir, prefix=".upload-") as tmp:
        path = Path(tmp) / (stem + ext)
        path.write_bytes(bytes(content))
        try:
            if ext in (".gltf", ".glb"):  # an upload may reference no file of the server
                from ..io.gltf import load_gltf

                load_gltf(path, allow_external=False)
            return load_file_figure(state, path, x, name=Path(base).stem,
                                    source={"upload": base})
        except ParseError as exc:
            line = f":{exc.line}" if exc.line else ""
            raise StudioError(f"{base}{line}: {exc.message}") from None
        except ManikinError as exc:
            raise StudioError(f"{base}: {str(exc).replace(str(path), base)}") from None
        except (ValueError, KeyError, IndexError, TypeError, UnicodeDecodeError,
                OverflowError) as exc:  # a reader's own failure on data it did not expect
            raise StudioError(f"{base}: cannot read this file ({exc})") from None
