"""``manikin convert IN OUT [--scale S] [--fps F] [--up Y|Z]``: convert between motion formats.

Formats by extension: ``.bvh``, ``.x3d`` (H-Anim X3D XML), ``.x3dv`` (ClassicVRML), ``.wrl``
(VRML97 H-Anim 1.1 PROTOs), ``.gltf`` / ``.glb``, MJCF ``.xml`` (a MuJoCo model, with the
clip as ``<keyframe>``s) and ``.npy`` (the clip as MuJoCo ``qpos`` rows of that model); ``IN``
(any readable file: also ``.urdf`` and MJCF) may also be a model name (``humanoid``,
``dog``, ``humanoid:loa=1``), written as its rest pose. ``--up Z`` says the input is Z-up: the
figure is turned −90° about X (a rotation of the root, never an axis swap) to +Y up.
``--scale`` multiplies every length (``0.01`` for centimetres to metres); ``--fps`` resamples.
"""

from __future__ import annotations

import sys

from . import _args


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "convert", help="convert between BVH, H-Anim X3D/X3DV/WRL, glTF and MJCF",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None)
    p.add_argument("input", metavar="IN", help="input file or model name")
    p.add_argument("output", metavar="OUT",
                   help="output file (.bvh .x3d .x3dv .wrl .gltf .glb .xml .npy)")
    p.add_argument("--scale", type=_args.scale, default=None,
                   help="multiply every length by S (1e-6 to 1e6)")
    p.add_argument("--fps", type=_args.fps, default=None,
                   help="resample at F frames per second (up to 10000)")
    p.add_argument("--up", choices=("Y", "Z", "y", "z"), default="Y",
                   help="up axis of the input (default Y); Z-up input is turned to Y-up")
    p.add_argument("--interpolation", choices=("LINEAR", "CUBICSPLINE", "STEP"), default=None,
                   help="glTF animation interpolation (default LINEAR)")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    from ..errors import ManikinError
    from ..io.formats import convert

    out = Path(args.output)
    src = Path(args.input)
    if not args.input.strip():
        raise ManikinError("IN: empty file name")
    if not src.exists() and (src.suffix or "/" in args.input):  # a bare word may be a model
        raise ManikinError(f"{args.input}: no such file")
    _args.check_output(src, out, args.input)
    save_options = {}
    if args.interpolation is not None:
        if out.suffix.lower() not in (".gltf", ".glb"):
            raise ManikinError("--interpolation applies to glTF output only")
        save_options["interpolation"] = args.interpolation
    m = convert(args.input, out, scale=args.scale, fps=args.fps, up=args.up.upper(),
                save_options=save_options)
    if not args.quiet:
        print(f"{args.input} -> {out}: {len(m.skeleton.names)} joints, {m.n_frames} frames at "
              f"{m.fps:.6g} fps", file=sys.stderr)
    return 0
