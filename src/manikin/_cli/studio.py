"""``manikin studio [FILE ...] [--host H] [--port P] [--project DIR] [--token T | --no-token]
[--allow-origin ORIGIN ...] [--drive FILE.csv [--drive-figure ID]]``."""

from __future__ import annotations

import argparse
import sys
import time

from . import _args


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "studio", help="pose and animate figures in the browser (several users at once)",
        description="Start the browser studio. The default scene is an adult, a child and a dog; "
                    "FILEs (BVH, H-Anim X3D/VRML, URDF) load as more figures, with their "
                    "animation.")
    p.add_argument("files", nargs="*", metavar="FILE",
                   help="figures to load (.bvh, .x3d, .x3dv, .wrl, .gltf, .glb, .urdf)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (default 127.0.0.1; 0.0.0.0: every interface)")
    p.add_argument("--port", type=_args.port, default=8080,
                   help="port 0-65535 (default 8080; 0: any free port)")
    p.add_argument("--project", metavar="DIR",
                   help="project folder: loaded at start if it holds a scene, saved on request "
                        "and autosaved")
    p.add_argument("--token", help="access token every browser must present (default: a "
                                   "random one, printed in the URL)")
    p.add_argument("--no-token", action="store_true",
                   help="serve without a token (loopback --host only): any program of any "
                        "user of this machine can then drive the studio")
    p.add_argument("--allow-origin", action="append", default=[], metavar="ORIGIN",
                   help="also let pages from ORIGIN (https://host[:port], or *) open the "
                        "studio's websocket, e.g. a reverse proxy's public address; repeatable")
    p.add_argument("--no-family", action="store_true",
                   help="start without the default adult, child and dog")
    p.add_argument("--drive", metavar="FILE.csv",
                   help="replay recorded tracker points (head, hands, ...; docs/studio.md, "
                        "Live avatars) into a figure at their recorded rate, looping")
    p.add_argument("--drive-figure", metavar="ID",
                   help="the figure --drive moves (default: the first humanoid)")
    p.set_defaults(func=run)


def build_studio(args: argparse.Namespace):
    """From parsed arguments: the ``Studio`` (not started), what to pass to its ``start`` as
    ``populate`` (the default family, built once the server listens, when nothing else needs
    the figures before; else ``None``), the notes to print and what ``--drive`` replays
    (``None`` or ``(recording, figure id)``). Every FILE is read here, before anything
    listens."""
    from pathlib import Path

    from ..errors import ManikinError
    from ..studio.app import Studio, default_family, load_file_figure
    from ..studio.persistence import SCENE_FILE

    if args.project is not None:
        if not str(args.project).strip():
            raise ManikinError("--project: empty folder name")
        if Path(args.project).exists() and not Path(args.project).is_dir():
            raise ManikinError(f"--project {args.project}: is a file, not a folder")
    for path in args.files:  # every file checked before the server is built
        if not Path(path).is_file():
            raise ManikinError(f"{path}: " + ("is a folder, not a file" if Path(path).is_dir()
                                              else "no such file"))
    studio = Studio(host=args.host, port=args.port, token=args.token,
                    open_access=args.no_token, allow_origins=args.allow_origin,
                    project=args.project)
    notes = []
    populate = None
    has_project = args.project is not None and (Path(args.project) / SCENE_FILE).exists()
    if not has_project:
        if not args.no_family and (args.files or args.drive is not None):
            default_family(studio.state)  # placed before the files; --drive picks from it
        elif not args.no_family:
            populate = default_family
        x = 1.2 * 2.5 if not args.no_family else 0.0
        for path in args.files:
            _fig, note = load_file_figure(studio.state, path, x=x)
            if note:
                notes.append(note)
            x += 1.2
    elif args.files:
        notes.append("the project already holds a scene: FILEs were not loaded again")
    drive = None
    if args.drive is not None:
        from ..studio.live import drive_target, load_tracker_csv

        recording = load_tracker_csv(args.drive)
        drive = (recording, drive_target(studio.state, recording, args.drive_figure))
    elif args.drive_figure is not None:
        raise ManikinError("--drive-figure: give the recording with --drive FILE.csv")
    return studio, populate, notes, drive


def _terminate(signum, frame):
    raise KeyboardInterrupt  # stop cleanly: the autosaver writes the last edits


def run(args: argparse.Namespace) -> int:
    import signal

    studio, populate, notes, drive = build_studio(args)
    signal.signal(signal.SIGTERM, _terminate)
    for note in notes:
        print(f"manikin studio: {note}")

    def listening(studio) -> None:  # the page loads in the browser while the scene is built
        urls = studio.urls
        print(f"manikin studio: open {urls[0]}", flush=True)
        for url in urls[1:]:
            print(f"manikin studio: from other machines: {url}", flush=True)
        if studio.token is not None:
            print(f"manikin studio: access token {studio.token} (browsers without it are refused)",
                  flush=True)

    try:  # a SIGTERM from here on is a clean stop too
        studio.start(on_listening=listening, populate=populate)
        if drive is not None:
            recording, figure = drive
            studio.replay(recording, figure)
            print(f"manikin studio: replaying {recording.source} ({len(recording)} rows, "
                  f"{recording.period:.2f} s, looping) into {figure}", flush=True)
        print(f"manikin studio: ready, {len(studio.state)} figures", flush=True)
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        print("manikin studio: stopping", file=sys.stderr)
    finally:
        studio.stop()
    return 0
