"""The ``gesticulate`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gesticulate.paths import default_data_root


def _cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from gesticulate.server.app import Settings, create_app

    settings = Settings(data_root=Path(args.data)) if args.data else Settings()
    uvicorn.run(create_app(settings), host=args.host, port=args.port, log_level="info")
    return 0


def _cmd_check_retarget(args: argparse.Namespace) -> int:
    from gesticulate.evaluation.retarget_fidelity import run

    print(run(Path(args.data), Path(args.images) if args.images else None))
    return 0


def _cmd_convert(args: argparse.Namespace) -> int:
    from gesticulate.formats.bvh import write_bvh
    from gesticulate.formats.motion_json import motion_to_json
    from gesticulate.importers.detect import import_motion

    motion = import_motion(args.input)
    out = Path(args.output)
    if out.suffix.lower() == ".json":
        out.write_text(json.dumps(motion_to_json(motion)))
    else:
        write_bvh(out, motion)
    print(f"{args.input} -> {out}: {motion.num_frames} frames at {motion.fps:g} fps on the canonical skeleton")
    return 0


def _cmd_library(args: argparse.Namespace) -> int:
    from gesticulate.library import cli_commands

    return cli_commands.run(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gesticulate", description="Speech in, 3D gestures out.")
    sub = parser.add_subparsers(dest="command", required=True)

    serve = sub.add_parser("serve", help="serve the web app and its API")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument("--data", help="motion data folder for the viewer's samples (default: ../shared/data)")
    serve.set_defaults(func=_cmd_serve)

    check = sub.add_parser("check-retarget", help="retarget every take and print the bone-direction fidelity")
    check.add_argument("--data", default=str(default_data_root()))
    check.add_argument("--images", help="also draw source/target pictures into this folder")
    check.set_defaults(func=_cmd_check_retarget)

    convert = sub.add_parser("convert", help="retarget a BVH or SMPL-X npz onto the canonical skeleton")
    convert.add_argument("input")
    convert.add_argument("-o", "--output", required=True, help="out.bvh or out.json")
    convert.set_defaults(func=_cmd_convert)

    library = sub.add_parser("library", help="build, list and show the semantic gesture library")
    lib_sub = library.add_subparsers(dest="library_command", required=True)
    lib_build = lib_sub.add_parser("build", help="rebuild models/library from the data folder")
    lib_build.add_argument("--data", default=str(default_data_root()))
    lib_build.add_argument("--out", help="library folder (default: models/library)")
    lib_build.add_argument("--audio", help="speech cache folder (default: build/library-audio)")
    lib_build.add_argument("--no-speech", action="store_true", help="skip espeak-ng (the manifest then has no speech)")
    lib_build.add_argument("--sheet", help="contact sheet PNG (default: docs/images/library_contact_sheet.png)")
    lib_build.add_argument("--no-sheet", action="store_true", help="do not draw the contact sheet (needs matplotlib)")
    lib_list = lib_sub.add_parser("list", help="table of the units: id, type, source, duration")
    lib_list.add_argument("--source", help="only units of this source (authored, labanotation, bandai)")
    lib_list.add_argument("--type", help="only units of this semantic type")
    lib_show = lib_sub.add_parser("show", help="everything about one unit")
    lib_show.add_argument("id")
    for p in (lib_list, lib_show):
        p.add_argument("--library", help="library folder to read (default: models/library)")
    library.set_defaults(func=_cmd_library)

    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (FileNotFoundError, ValueError) as err:
        print(f"gesticulate: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
