"""``gesticulate library build | list | show ID``."""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

from gesticulate.paths import REPO_ROOT

DEFAULT_AUDIO = REPO_ROOT / "build" / "library-audio"
DEFAULT_SHEET = REPO_ROOT / "docs" / "images" / "library_contact_sheet.png"


def _build(args: argparse.Namespace) -> int:
    from gesticulate.library.build import BuildConfig, build, contact_sheet_units
    from gesticulate.library.store import LIBRARY_DIR, load_library

    out = Path(args.out) if args.out else LIBRARY_DIR
    audio = None if args.no_speech else Path(args.audio) if args.audio else DEFAULT_AUDIO
    try:
        result = build(BuildConfig(Path(args.data), out_dir=out, audio_dir=audio))
    except ValueError as err:  # the texts break their rules: say which, no trace
        print(f"gesticulate: {err}", file=sys.stderr)
        return 2
    units = result["units"]
    counts = Counter(u.source for u in units)
    types = {u.type for u in units}
    print(f"{len(units)} units, {len(types)} semantic types, {len(units) / len(types):.2f} variants per type")
    print(f"{'source':<14}{'units':>7}{'types':>7}")
    for source in ("authored", "labanotation", "bandai"):
        n_types = len({u.type for u in units if u.source == source})
        print(f"{source:<14}{counts[source]:>7}{n_types:>7}")
    info = result["info"]
    if "bandai_rotation_step_p999_deg" in info:
        print(f"Bandai per-frame rotation step, 99.9th percentile: {info['bandai_rotation_step_p999_deg']} deg; "
              f"flip bound {info['flip_bound_deg']} deg; rejected: {len(info['rejected_by_flip_check'])}")
    print(f"wrote {out} in {result['seconds']:.1f} s")
    if not args.no_sheet:
        from gesticulate.library.contact_sheet import draw_sheet

        lib = load_library(out)
        sheet = Path(args.sheet) if args.sheet else DEFAULT_SHEET
        draw_sheet([(u.id, lib.motion(u.id)) for u in contact_sheet_units(lib.units)], sheet, columns=6)
        print(f"contact sheet: {sheet}")
    return 0


def _list(args: argparse.Namespace) -> int:
    from gesticulate.library.store import load_library

    lib = load_library(Path(args.library) if args.library else None)
    rows = [u for u in lib.units if (not args.source or u.source == args.source) and (not args.type or u.type == args.type)]
    width = max([len(u.id) for u in rows] + [2])
    type_width = max([len(u.type) for u in rows] + [4])
    print(f"{'id':<{width}}  {'type':<{type_width}}  {'source':<12}  {'duration':>8}")
    for u in rows:
        print(f"{u.id:<{width}}  {u.type:<{type_width}}  {u.source:<12}  {u.duration:>7.2f}s")
    print(f"{len(rows)} units")
    return 0


def _show(args: argparse.Namespace) -> int:
    from gesticulate.library.store import load_library

    lib = load_library(Path(args.library) if args.library else None)
    try:
        u = lib.get(args.id)
    except KeyError as err:
        print(f"gesticulate: {err.args[0]}", file=sys.stderr)
        return 2
    print(f"{u.id}  ({u.type})")
    print(f"  {u.description}")
    print(f"  source: {u.source}, {u.origin}")
    print(f"  licence: {u.licence}")
    print(f"  side: {u.side}{', mirrored' if u.mirrored else ''}")
    print(f"  motion: {u.frames} frames at {u.fps:g} fps = {u.duration:.2f} s")
    print(f"  keywords: {', '.join(u.keywords)}")
    for k, s in enumerate(u.sentences):
        sp = next((x for x in u.speech if x.sentence == k), None)
        voice = f"  [{sp.voice} p{sp.pitch} s{sp.rate} g{sp.gap}: {sp.seconds:.2f} s]" if sp else ""
        print(f"  {k + 1}. {s}{voice}")
    return 0


def run(args: argparse.Namespace) -> int:
    return {"build": _build, "list": _list, "show": _show}[args.library_command](args)
