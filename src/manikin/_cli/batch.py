"""``manikin batch JOB INPUTS... --out DIR``: run a job over a corpus of clips.

JOB is ``positions`` (world joint positions, one .npz per clip, and summary.csv), ``convert``
(``--to FORMAT``), ``fit`` (retarget to the H-Anim humanoid by segment directions with planted
feet, ``manikin.retarget``: a BVH and a residual CSV per clip) or ``stats`` (joint-angle
ranges against human ranges of motion). INPUTS are files, folders or globs. The job runs on a
local Dask cluster of ``--workers`` processes (default: the machine's cores; 0 runs in this
process), or on the cluster of ``--scheduler tcp://host:port``.
A rerun skips clips whose outputs are complete; clips that fail are listed in failures.csv and
the exit code is 1.
"""

from __future__ import annotations

import sys

from . import _args


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "batch", help="run positions, convert, fit or stats over many clips (Dask)",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None)
    p.add_argument("job", choices=("positions", "convert", "fit", "stats"), metavar="JOB",
                   help="positions, convert, fit or stats")
    p.add_argument("inputs", nargs="+", metavar="INPUTS", help="files, folders or globs")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--workers", type=_args.count, default=None, metavar="N",
                   help="local worker processes (default: the machine's cores; 0: no Dask)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on this Dask cluster, e.g. tcp://10.0.0.5:8786")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no summary")
    p.add_argument("--to", default=None, metavar="FORMAT",
                   help="convert: output format (bvh, x3d, x3dv, wrl, gltf, glb)")
    p.add_argument("--map", default=None, metavar="FILE",
                   help="fit/stats: joint-name map, a JSON file or a preset (cmu, cmu-max, "
                        "lafan1, mixamo); default for fit: automatic from names and topology")
    p.add_argument("--scale", type=_args.scale, default=None,
                   help="fit: metres per file unit; convert: multiply lengths by it "
                        "(default for fit: estimated from the figure's size)")
    p.add_argument("--up", choices=("Y", "Z", "y", "z"), default=None,
                   help="up axis of the input (default Y)")
    p.add_argument("--stature", type=_args.positive, default=None,
                   help="fit: stature of the humanoid in metres (default: the capture's)")
    p.add_argument("--proportions", choices=("target", "capture"), default=None,
                   help="fit: the humanoid's own bone lengths (default) or the capture's")
    p.add_argument("--keep", choices=("hands",), default=None,
                   help="fit: also hold the wrists at the capture's world positions")
    p.add_argument("--no-limits", action="store_true",
                   help="fit: let the humanoid leave its joint limits (closer directions)")
    p.add_argument("--no-contacts", action="store_true",
                   help="fit: do not pin the feet the capture plants")
    p.add_argument("--show-map", action="store_true",
                   help="fit: print which capture joint drives which humanoid joint, once per "
                        "rig (clips with the same joint names share a map)")
    p.add_argument("--no-resume", action="store_true",
                   help="redo every clip, even those whose outputs are complete")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..batch.runner import run_batch
    from ..errors import ManikinError

    options = {}
    if args.job == "convert":
        if not args.to:
            raise ManikinError("convert needs --to FORMAT (bvh, x3d, x3dv, wrl, gltf, glb)")
        options.update(to=args.to, scale=args.scale, up=(args.up or "Y").upper())
    elif args.to:
        raise ManikinError("--to applies to the convert job only")
    fit_only = (args.proportions, args.keep, args.no_limits, args.no_contacts, args.show_map)
    if args.job == "fit":
        options.update(map=args.map, scale=args.scale,
                       up=None if args.up is None else args.up.upper(), stature=args.stature,
                       proportions=args.proportions or "target",
                       keep=(args.keep,) if args.keep else (), limits=not args.no_limits,
                       contacts=not args.no_contacts)
    elif any(fit_only):
        raise ManikinError("--proportions, --keep, --no-limits, --no-contacts and --show-map "
                           "apply to the fit job only")
    if args.job == "stats":
        options.update(map=args.map, scale=args.scale,
                       up=None if args.up is None else args.up.upper(), stature=args.stature)
    elif args.job != "fit" and (args.map or args.stature):
        raise ManikinError("--map and --stature apply to the fit and stats jobs only")
    if args.job == "positions" and (args.scale or args.up):
        raise ManikinError("positions are written in the file's own units and axes; "
                           "--scale and --up do not apply")
    if args.show_map:
        _show_maps(args)
    report = run_batch(args.job, args.inputs, args.out, workers=args.workers,
                       scheduler=args.scheduler, progress=not args.quiet,
                       resume=not args.no_resume, **options)
    if not args.quiet:
        where = (f"{report.workers} worker(s)" if report.workers else "this process")
        print(f"manikin batch {args.job}: {report.clips} clips, {report.ran} run on {where}, "
              f"{report.skipped} already done, {len(report.failed)} failed; "
              f"{report.frames} frames in {report.seconds:.1f} s; tables in {report.out}",
              file=sys.stderr)
    for f in report.failed:
        print(f"manikin batch {args.job}: failed: {f['path']}: {f['error']}", file=sys.stderr)
    return 0 if report.ok else 1


def _show_maps(args) -> None:
    """Print the fit's joint map once per distinct rig of the corpus (before running it)."""
    from ..batch.runner import collect_clips
    from ..errors import ManikinError
    from ..io.formats import load, to_motion
    from ..retarget import map_table
    from ._showmap import format_map

    rigs = {}  # joint names -> (skeleton, [clip keys])
    for key, path in collect_clips(args.inputs, args.out):
        try:
            sk = to_motion(load(path)).skeleton
        except ManikinError:
            continue  # the run reports it in failures.csv
        rigs.setdefault(tuple(sk.names), (sk, []))[1].append(key)
    for sk, keys in rigs.values():
        clips = ", ".join(keys[:3]) + (f" and {len(keys) - 3} more" if len(keys) > 3 else "")
        try:
            smap, label, rows = map_table(sk, "adult", name_map=args.map, stature=args.stature)
        except ManikinError as exc:
            print(f"clips: {clips}: {exc}")
            continue
        print(format_map(smap, label, rows, clips))
