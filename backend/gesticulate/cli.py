"""The ``gesticulate`` command line."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from gesticulate.paths import default_data_root
from gesticulate.transcript.asr_model import AsrModelError

if TYPE_CHECKING:
    from gesticulate.transcript.engines import AsrConfig

Subparsers = argparse._SubParsersAction  # the type argparse gives subcommand groups


def _cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from gesticulate.server.app import ModelLoadError, create_app
    from gesticulate.server.settings import Settings

    # Precedence: defaults < GESTICULATE_* environment variables < these flags (see docs/RELIABILITY.md).
    settings = Settings.from_env(data_root=Path(args.data) if args.data else None,
                                 home=Path(args.home) if args.home else None, workers=args.workers)
    _asr(args)  # checked here; the synthesis processes read the choice from their environment
    for name, value in (("GESTICULATE_ASR", args.asr), ("GESTICULATE_ASR_MODEL", args.asr_model)):
        if value:
            os.environ[name] = str(value)
    try:
        app = create_app(settings)
    except ModelLoadError as err:
        print(f"gesticulate: cannot start the server: {err}", file=sys.stderr)
        return 2
    print(f"gesticulate: takes are kept in {settings.home}", file=sys.stderr)
    uvicorn.run(app, host=args.host, port=args.port, log_level="info")
    return 0


def _cmd_synth(args: argparse.Namespace) -> int:
    from gesticulate.audio.decode import decode_audio
    from gesticulate.formats.bvh import write_bvh
    from gesticulate.importers.detect import import_motion
    from gesticulate.pipeline import SynthesisRequest, Synthesizer
    from gesticulate.pipeline.progress import TerminalProgress
    from gesticulate.pipeline.stream import drawing_threads, synthesize_streamed

    speech = Path(args.speech)
    if not speech.is_file():
        raise FileNotFoundError(f"no such audio file: {speech}")
    seed_pose = import_motion(args.seed_pose) if args.seed_pose else None
    request = SynthesisRequest(args.style or "", args.transcript, args.gamma, args.seed, seed_pose, args.steps)
    t0 = time.perf_counter()
    audio = decode_audio(speech, max_seconds=args.max_seconds)  # first: a bad file is said at once
    decoded = time.perf_counter() - t0
    # The drawing models load beside the recogniser's first chunk: a fresh process pays less than their 3-4 s.
    synthesizer = Synthesizer.load(threads=drawing_threads(args.threads), asr=_asr(args), background=True)
    bar = TerminalProgress()
    try:
        # Made as the server makes takes: front to back, recognition overlapping the drawing (one core each).
        result = synthesize_streamed(synthesizer, audio, request, lambda piece: None, bar, {"decode": decoded})
    finally:
        bar.close()
    write_bvh(args.output, result.motion)
    if args.json:
        Path(args.json).write_text(json.dumps(result.document()))
    took = result.timings["decode"] + result.timings["stream"]
    gamma = "none (no style)" if result.gamma is None else f"{result.gamma:.3f}"
    print(f"{args.speech}: {result.audio.duration:.2f} s of speech, {len(result.words)} words, "
          f"{len(result.placements)} retrieved gestures, gamma {gamma} -> {args.output} "
          f"({result.motion.num_frames} frames) in {took:.1f} s")
    for p in result.placements:
        print(f"  {p.start:7.2f}-{p.end:6.2f} s  {p.type:<20} on {p.word_text!r} (score {p.score:.3f})")
    if result.motion.meta.get("notice"):
        print(f"language {result.motion.meta['language']}: {result.motion.meta['notice']}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from gesticulate.pipeline.bench import format_bench, run_bench

    report = run_bench(Path(args.speech) if args.speech else None, long_minutes=args.long_minutes, threads=args.threads,
                       asr=_asr(args), repeats=args.repeats)
    print(format_bench(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


def _cmd_eval_synthesis(args: argparse.Namespace) -> int:
    from gesticulate.evaluation.placement import evaluate_placement, format_placement
    from gesticulate.pipeline import Synthesizer

    synthesizer = Synthesizer.load(threads=args.threads, asr=_asr(args))
    report = {"given": evaluate_placement(synthesizer), "recognised": evaluate_placement(synthesizer, recognise=True)}
    print(format_placement(report["given"]))
    print(format_placement(report["recognised"]))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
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


def _cmd_train_generator(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from gesticulate.diffusion.config import GeneratorConfig
    from gesticulate.training.train import TrainConfig, train

    tc = TrainConfig(data_root="" if args.no_default_data else str(Path(args.data_root)), extra=list(args.data or []),
                     minutes=args.minutes, max_steps=args.steps, batch=args.batch, seed=args.seed, threads=args.threads,
                     checkpoint_minutes=args.checkpoint_minutes)
    if args.p_speech is not None:
        tc = replace(tc, p_speech=args.p_speech)
    if args.p_paired is not None:
        tc = replace(tc, p_paired=args.p_paired)
    if args.speech_normal is not None:
        tc = replace(tc, speech_normal=args.speech_normal)
    if args.paired_contents:
        tc = replace(tc, paired_contents=tuple(c.strip() for c in args.paired_contents.split(",") if c.strip()))
    if args.out:
        tc = replace(tc, out_dir=args.out)
    if args.checkpoint_dir:
        tc = replace(tc, checkpoint_dir=args.checkpoint_dir)
    cfg = GeneratorConfig.load(Path(args.config)) if args.config else GeneratorConfig()
    result = train(cfg, tc)
    print(f"trained {result.steps} steps in {result.seconds:.0f} s on {result.world_size} process(es), "
          f"final Huber loss {result.final_loss:.4f}")
    return 0


def _cmd_eval_generator(args: argparse.Namespace) -> int:
    from gesticulate.evaluation.generator_metrics import format_report, run_evaluation

    report = run_evaluation(Path(args.data_root), Path(args.model) if args.model else None, steps=args.steps, seeds=args.seeds,
                            speech_seeds=args.speech_seeds, filmstrip=Path(args.filmstrip) if args.filmstrip else None)
    print(format_report(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


def _cmd_train_eval_nets(args: argparse.Namespace) -> int:
    from gesticulate.diffusion.representation import Normalizer
    from gesticulate.diffusion.sampler import DEFAULT_DIR
    from gesticulate.evaluation.generator_metrics import EVAL_DIR, build_eval_nets

    normalizer = Normalizer.load(Path(args.model or DEFAULT_DIR) / "normalizer.npz")
    print(build_eval_nets(Path(args.data_root), normalizer, Path(args.out) if args.out else EVAL_DIR))
    return 0


def _cmd_train_retrieval(args: argparse.Namespace) -> int:
    from gesticulate.retrieval.cli_commands import RUNS_DIR, train_all
    from gesticulate.retrieval.config import ABLATIONS

    ablations = [] if args.no_ablations else ["full_short", *ABLATIONS]
    done = train_all(args.minutes, args.steps, args.ablation_minutes, args.ablation_steps, ablations, threads=args.threads,
                     ablation_width=args.ablation_width, seed=args.seed, runs=Path(args.runs) if args.runs else RUNS_DIR,
                     out=Path(args.out) if args.out else None, frame_context=args.frame_context)
    print(json.dumps(done))
    return 0


def _cmd_eval_retrieval(args: argparse.Namespace) -> int:
    from gesticulate.retrieval.cli_commands import RUNS_DIR, eval_all, format_tables

    report = eval_all(asr_items=args.asr, model_dir=Path(args.model) if args.model else None,
                      runs=Path(args.runs) if args.runs else RUNS_DIR)
    print(format_tables(report))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


def _cmd_eval_semantic(args: argparse.Namespace) -> int:
    from gesticulate.retrieval.cli_commands import eval_semantic

    report = eval_semantic(Path(args.data_root), words_from=args.words, model_dir=Path(args.model) if args.model else None)
    print(json.dumps({k: v for k, v in report.items() if k not in ("placed", "labelled")}, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


def _asr(args: argparse.Namespace) -> AsrConfig:
    from gesticulate.transcript.engines import AsrConfig

    return AsrConfig.from_env(args.asr, Path(args.asr_model) if args.asr_model else None, getattr(args, "threads", None))


def _add_asr_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--asr", choices=("whisper", "pocketsphinx"),
                        help="speech recogniser (default: $GESTICULATE_ASR or whisper)")
    parser.add_argument("--asr-model", metavar="DIR",
                        help="a faster-whisper model folder (default: $GESTICULATE_ASR_MODEL or the installed Whisper base)")


def _cmd_idle(args: argparse.Namespace) -> int:
    from gesticulate.diffusion.sampler import Generator
    from gesticulate.pipeline.idle import IDLE_FILE, IdleConfig, make_idle, save_idle
    from gesticulate.text.encoder import default_encoder

    config = IdleConfig(style=args.style, seconds=args.seconds, seed=args.seed)
    motion = make_idle(Generator.load(threads=2), default_encoder(), config)
    out = Path(args.output) if args.output else IDLE_FILE
    save_idle(motion, out)
    print(f"idle motion: {motion.num_frames} frames, style {config.style!r}, seed {config.seed} -> {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gesticulate", description="Speech in, 3D gestures out.")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (_add_serve, _add_synth, _add_bench, _add_check_retarget, _add_convert, _add_library, _add_train, _add_eval,
                _add_idle):
        add(sub)
    return parser


def _add_serve(sub: Subparsers) -> None:
    serve = sub.add_parser("serve", help="serve the web app and its API")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8000)
    serve.add_argument("--data", help="motion data folder for the viewer's samples (default: ../shared/data)")
    serve.add_argument("--home", help="folder for the takes (default: $GESTICULATE_HOME or ~/.local/share/gesticulate)")
    serve.add_argument("--workers", type=int, help="takes made at the same time (default: $GESTICULATE_WORKERS or 2)")
    _add_asr_flags(serve)
    serve.set_defaults(func=_cmd_serve)


def _add_synth(sub: Subparsers) -> None:
    synth = sub.add_parser("synth", help="speech in, gestures out: a BVH (and the motion JSON) for an audio file")
    synth.add_argument("speech", help="wav, mp3, ogg/opus, webm/opus, m4a, flac, ...")
    synth.add_argument("-o", "--output", required=True, help="out.bvh")
    synth.add_argument("--json", help="also write the motion JSON (words, retrieved gestures, gamma) here")
    synth.add_argument("--style", help='style command, e.g. "excited" or "tired and sad"')
    synth.add_argument("--transcript", help="what is said: aligned to the audio instead of recognised")
    synth.add_argument("--gamma", type=float, help="style guidance weight in [-2, 1] (default: automatic, eq. 24)")
    synth.add_argument("--seed", type=int, default=0, help="random seed: the same seed gives the same motion")
    synth.add_argument("--seed-pose", help="BVH whose last frames the motion starts from (default: a neutral stance)")
    synth.add_argument("--steps", type=int, help="DDIM steps (default: the model's)")
    synth.add_argument("--threads", type=int, default=2,
                       help="CPU cores to use: Whisper takes one, the drawing the rest (pocketsphinx: its processes)")
    _add_asr_flags(synth)
    synth.add_argument("--max-seconds", type=float, default=None, help="refuse longer audio")
    synth.set_defaults(func=_cmd_synth)


def _add_bench(sub: Subparsers) -> None:
    bench = sub.add_parser("bench", help="time the whole pipeline on real speech (stages, real-time factor, memory)")
    bench.add_argument("speech", nargs="?", help="speech file (default: the BEAT2 take in the data folder)")
    bench.add_argument("--long-minutes", type=float, default=10.0, help="also a input this long, made by repetition (0: skip)")
    bench.add_argument("--threads", type=int, default=2)
    bench.add_argument("--repeats", type=int, default=1,
                       help="run the recognised, streamed and cold cases this many times, alternating; report medians")
    _add_asr_flags(bench)
    bench.add_argument("--json", help="also write the figures to this JSON file")
    bench.set_defaults(func=_cmd_bench)


def _add_check_retarget(sub: Subparsers) -> None:
    check = sub.add_parser("check-retarget", help="retarget every take and print the bone-direction fidelity")
    check.add_argument("--data", default=str(default_data_root()))
    check.add_argument("--images", help="also draw source/target pictures into this folder")
    check.set_defaults(func=_cmd_check_retarget)


def _add_convert(sub: Subparsers) -> None:
    convert = sub.add_parser("convert", help="retarget a BVH or SMPL-X npz onto the canonical skeleton")
    convert.add_argument("input")
    convert.add_argument("-o", "--output", required=True, help="out.bvh or out.json")
    convert.set_defaults(func=_cmd_convert)


def _add_library(sub: Subparsers) -> None:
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


def _add_train(sub: Subparsers) -> None:
    train_cmd = sub.add_parser("train", help="train a model").add_subparsers(dest="what", required=True)
    gen = train_cmd.add_parser("generator", help="train the diffusion generator (run under torchrun for DDP)")
    gen.add_argument("--data-root", default=str(default_data_root()), help="Bandai + the BEAT2 take (default: ../shared/data)")
    gen.add_argument("--no-default-data", action="store_true", help="train on the --data folders only")
    gen.add_argument("--data", action="append", metavar="beat:PATH|beat2:PATH", help="also train on a BEAT or BEAT2 folder")
    gen.add_argument("--minutes", type=float, default=20.0, help="wall-clock training budget")
    gen.add_argument("--steps", type=int, default=0, help="stop after this many steps instead (0: use --minutes)")
    gen.add_argument("--batch", type=int, default=16, help="windows per step and process")
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--threads", type=int, default=0, help="torch threads per process (0: default)")
    gen.add_argument("--p-speech", type=float, help="share of training windows drawn from takes with speech (default: 0.5)")
    gen.add_argument("--p-paired", type=float,
                     help="share of the speechless windows given speech (espeak-ng and the takes' own), "
                          "the motion time-warped to it (default: 0, off)")
    gen.add_argument("--speech-normal", type=float,
                     help="share of the speech takes' windows shown with the style 'normal' (default: 0.5)")
    gen.add_argument("--paired-contents", help="comma-separated Bandai contents that --p-paired may pair with speech "
                                               "(e.g. guide,respond,call; default: all)")
    gen.add_argument("--out", help="model folder for the ONNX export (default: models/generator)")
    gen.add_argument("--checkpoint-dir", help="torch checkpoint folder (default: build/generator); a run started again "
                                              "with the same folder and settings resumes from its resume.pt")
    gen.add_argument("--checkpoint-minutes", type=float, default=5.0,
                     help="write the resumable state this often (default: %(default)s; 0: only at the end)")
    gen.add_argument("--config", help="GeneratorConfig JSON (model size, window, dropout; default: the shipped sizes)")
    gen.set_defaults(func=_cmd_train_generator)
    nets = train_cmd.add_parser("eval-nets", help="train the FGD motion autoencoder and the style classifier")
    nets.add_argument("--data-root", default=str(default_data_root()))
    nets.add_argument("--model", help="generator folder whose normaliser to use (default: models/generator)")
    nets.add_argument("--out", help="folder for the two networks (default: build/generator-eval)")
    nets.set_defaults(func=_cmd_train_eval_nets)
    ret = train_cmd.add_parser("retrieval", help="train the speech-to-gesture retrieval encoders and their ablations")
    ret.add_argument("--minutes", type=float, default=11.0, help="wall-clock budget of the full model (0: skip it)")
    ret.add_argument("--steps", type=int, default=3000, help="step budget of the full model")
    ret.add_argument("--ablation-minutes", type=float, default=2.0, help="budget of each ablation model")
    ret.add_argument("--ablation-steps", type=int, default=400)
    ret.add_argument("--ablation-width", type=int, default=32, help="channel width of the ablation models (0: as the full model)")
    ret.add_argument("--no-ablations", action="store_true")
    # One thread: on a loaded shared CPU two torch threads made a step ~7x slower.
    ret.add_argument("--threads", type=int, default=1)
    ret.add_argument("--seed", type=int, default=0)
    ret.add_argument("--frame-context", type=float, default=None,
                     help="how often the frame level reads a clip inside other clips' speech (default: the config's)")
    ret.add_argument("--runs", help="folder of the run folders (default: build/retrieval/runs)")
    ret.add_argument("--out", help="model folder to export the full model to (default: models/retrieval)")
    ret.set_defaults(func=_cmd_train_retrieval)


def _add_eval(sub: Subparsers) -> None:
    eval_cmd = sub.add_parser("eval", help="evaluate a model").add_subparsers(dest="what", required=True)
    ev = eval_cmd.add_parser("generator", help="capture, model, shuffled audio, no audio, random clips: smoothness, "
                                                "likeness, BeatAlign, coupling, style; PASS/FAIL per issue #17 target")
    ev.add_argument("--data-root", default=str(default_data_root()))
    ev.add_argument("--model", help="generator folder (default: models/generator)")
    ev.add_argument("--steps", type=int, default=None, help="DDIM steps (default: the model's)")
    ev.add_argument("--seeds", type=int, default=10, help="samples per style prompt (default: %(default)s)")
    ev.add_argument("--speech-seeds", type=int, default=60,
                    help="samples per condition on the held-out speech (default: %(default)s)")
    ev.add_argument("--json", help="also write the figures to this JSON file")
    ev.add_argument("--filmstrip", help="also draw capture and the model on 8 s of the held-out speech to this PNG")
    ev.set_defaults(func=_cmd_eval_generator)
    evr = eval_cmd.add_parser("retrieval", help="the paper's retrieval tables (1 and 5) on the held-out split")
    evr.add_argument("--json", help="also write the figures to this JSON file")
    evr.add_argument("--asr", type=int, default=0, help="first transcribe this many held-out queries with the recogniser")
    evr.add_argument("--model", help="model folder (default: models/retrieval)")
    evr.add_argument("--runs", help="folder of the ablations' runs (default: build/retrieval/runs)")
    evr.set_defaults(func=_cmd_eval_retrieval)
    evm = eval_cmd.add_parser("semantic", help="the BEAT2 take: labelled words against the retriever's placements")
    evm.add_argument("--data-root", default=str(default_data_root()))
    evm.add_argument("--words", choices=("recognised", "aligned"), default="recognised",
                     help="the recogniser's words (default) or the take's TextGrid alignment")
    evm.add_argument("--json", help="also write the figures (and every placement) to this JSON file")
    evm.add_argument("--model", help="retrieval model folder (default: models/retrieval)")
    evm.set_defaults(func=_cmd_eval_semantic)
    evs = eval_cmd.add_parser("synthesis", help="are retrieved gestures placed on their words? (novel sentences, unseen voice)")
    evs.add_argument("--json", help="also write the figures to this JSON file")
    evs.add_argument("--threads", type=int, default=2)
    _add_asr_flags(evs)
    evs.set_defaults(func=_cmd_eval_synthesis)


def _add_idle(sub: Subparsers) -> None:
    idle = sub.add_parser("idle", help="draw the character's motion while nobody speaks (models/idle/idle.npz)")
    idle.add_argument("-o", "--output", help="npz file (default: models/idle/idle.npz)")
    idle.add_argument("--style", default="calm and relaxed")
    idle.add_argument("--seconds", type=float, default=14.0)
    idle.add_argument("--seed", type=int, default=0)
    idle.set_defaults(func=_cmd_idle)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except (FileNotFoundError, ValueError, AsrModelError) as err:
        print(f"gesticulate: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # Output piped into `head` and cut short: not an error.
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
