"""Seed files for the fuzzer: every real file in tests/data, plus glTF / GLB / gzip'd VRML and a
studio project written by manikin from them (tests/data has no such files of its own).

``seeds(small=True)`` gives cut-down versions (a few frames) so that the in-suite run is fast.
"""

from __future__ import annotations

import functools
import gzip
import json
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "data"

#: reader name -> file extension it reads
EXTENSIONS = {"bvh": ".bvh", "x3d": ".x3d", "x3dv": ".x3dv", "wrl": ".wrl", "wrz": ".wrl",
              "gltf": ".gltf", "glb": ".glb", "urdf": ".urdf", "project": ".json"}


def _short_bvh(text: str, frames: int = 4) -> str:
    head, sep, rest = text.partition("MOTION")
    lines = rest.strip().splitlines()
    body = [ln for ln in lines[2:2 + frames]]
    return f"{head}{sep}\nFrames: {len(body)}\n{lines[1]}\n" + "\n".join(body) + "\n"


@functools.lru_cache(maxsize=2)
def seeds(small: bool = False) -> dict[str, list[tuple[str, bytes]]]:
    """reader -> [(seed name, bytes)]."""
    import tempfile

    from manikin.io.bvh import load_bvh
    from manikin.io.gltf import save_gltf
    from manikin.io.hanim import save_hanim

    out: dict[str, list[tuple[str, bytes]]] = {k: [] for k in EXTENSIONS}
    bvhs = sorted((DATA / "bvh").glob("*.bvh"))
    for f in bvhs:
        raw = f.read_bytes()
        if small:
            raw = _short_bvh(raw.decode("latin-1")).encode("latin-1")
        out["bvh"].append((f.name, raw))
    for f in sorted((DATA / "hanim").iterdir()):
        kind = {".x3d": "x3d", ".x3dv": "x3dv", ".wrl": "wrl"}.get(f.suffix)
        if kind and not small:
            out[kind].append((f.name, f.read_bytes()))
    for f in sorted((DATA / "urdf").glob("*.urdf")):
        if not small or f.stat().st_size < 40_000:
            out["urdf"].append((f.name, f.read_bytes()))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        picks = ["fairmotion_sinusoidal.bvh", "pybvh_bvh_test2_yxz.bvh"]
        for name in picks:
            src = tmp / name
            src.write_bytes(_short_bvh((DATA / "bvh" / name).read_text("latin-1"), 12).encode())
            m = load_bvh(src)
            for ext in (".x3d", ".x3dv", ".wrl"):
                dst = tmp / (src.stem + ext)
                save_hanim(m, dst)
                out[ext[1:]].append((dst.name, dst.read_bytes()))
            for ext, interp in ((".gltf", "LINEAR"), (".glb", "CUBICSPLINE"), (".gltf", "STEP")):
                dst = tmp / f"{src.stem}_{interp}{ext}"
                save_gltf(m, dst, interpolation=interp)
                out[ext[1:]].append((dst.name, dst.read_bytes()))
        for name, raw in out["wrl"]:
            out["wrz"].append((name + ".gz", gzip.compress(raw, mtime=0)))
        out["project"].append(("scene.json", _project(tmp)))
    return out


def _project(tmp: Path) -> bytes:
    from manikin.studio.app import default_family
    from manikin.studio.persistence import save_project
    from manikin.studio.state import StudioState

    st = StudioState()
    default_family(st)
    folder = tmp / "project"
    save_project(st, folder)
    doc = json.loads((folder / "scene.json").read_text())
    doc["figures"] = doc["figures"][:2]
    return json.dumps(doc, indent=1).encode()
