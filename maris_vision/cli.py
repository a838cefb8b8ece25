"""The `maris` command: render, calibrate, benchmark.

Every user-facing failure (missing file, unknown name, malformed config) is a `MarisError`, printed
as one line naming the file and the problem, with exit code 2.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from maris_vision.errors import MarisError

log = logging.getLogger("maris")


def _render(args: argparse.Namespace) -> None:
    from maris_vision.render import scene

    if args.contact_sheet:
        out = Path(args.out or "out/contact_sheet.png")
        if out.suffix.lower() != ".png":
            out = out / "contact_sheet.png"
        scene.write_contact_sheet(out, world=args.world, objects=args.objects, seed=args.seed, lighting=args.lighting)
        print(f"contact sheet: {out}")
        return
    if not args.out:
        raise MarisError("--out DIR is required (or use --contact-sheet)")
    written = scene.render_view(
        Path(args.out), world=args.world, water=args.water, objects=args.objects, seed=args.seed, lighting=args.lighting
    )
    print(f"wrote {len(written)} files to {args.out}")


def _calib(args: argparse.Namespace) -> None:
    from maris_vision.calib import underwater

    report = underwater.calibrate_underwater(
        out=Path(args.out), water=args.water, views=args.views, seed=args.seed, world=args.world
    )
    print(report.summary())


def _rig(args: argparse.Namespace) -> None:
    from maris_vision.rig import StereoRig

    rig = StereoRig.load(args.path)
    print(
        f"{args.path}: {rig.image_width}x{rig.image_height}, baseline {rig.baseline_m * 1000:.2f} mm, "
        f"fx {rig.K1[0, 0]:.2f} / {rig.K2[0, 0]:.2f} px, D1 {rig.D1.round(5).tolist()}, D2 {rig.D2.round(5).tolist()}"
    )


def _dataset_generate(args: argparse.Namespace) -> None:
    from maris_vision.datasets import generator

    rendered = generator.generate(args.spec, args.out, workers=args.workers, ray_address=args.ray)
    print(f"{args.out}: {rendered} scenes rendered")


def _dataset_check(args: argparse.Namespace) -> None:
    from maris_vision.datasets.check import check_dataset

    print(f"{args.dir}: OK\n{check_dataset(args.dir).text()}")


def _matrix_generate(args: argparse.Namespace) -> None:
    from maris_vision.datasets.matrix import generate_matrix

    rendered = generate_matrix(args.matrix, args.out, workers=args.workers, ray_address=args.ray)
    print(f"{args.out}: {rendered} scenes rendered")


def _matrix_eval(args: argparse.Namespace) -> None:
    from maris_vision.datasets.matrix_eval import evaluate_matrix

    summary = evaluate_matrix(args.dir, args.out, method=args.method, switches=_switches(args), workers=args.workers, ray_address=args.ray)
    small = sum(cell["too_small"] for cell in summary["cells"])
    print(f"{args.out}: {len(summary['cells'])} cells ({small} too small to tell); report in {args.out}/report.md")


def _eval(args: argparse.Namespace) -> None:
    from maris_vision.datasets import evaluate

    if args.compare:
        print(evaluate.compare(*args.compare))
        return
    if args.dataset is None or args.out is None:
        raise MarisError("maris eval needs DATASET_DIR and --out OUT_DIR (or --compare OUT_A OUT_B)")
    summary = evaluate.evaluate(args.dataset, args.out, method=args.method, limit=args.limit, switches=_switches(args), scenes=args.scenes)
    overall = summary["overall"]
    print(
        f"{args.out}: {overall['frames']} frames; grasp-ready {overall.get('grasp_ready_10mm_5deg', float('nan')):.3f}, "
        f"5 cm/5 deg {overall.get('rbot_5cm_5deg', float('nan')):.3f}, median translation error "
        f"{overall.get('translation_error_mm_median', float('nan')):.1f} mm; report in {args.out}/report.md"
    )


def _switches(args: argparse.Namespace) -> dict[str, bool]:
    """The tracker switches set on the command line (--no-arm-mask, --preprocess, ...), by TrackerConfig field."""
    return {name: getattr(args, name) for name in ABLATION_FLAGS if getattr(args, name) is not None}


def _train(args: argparse.Namespace) -> None:
    from maris_vision.training.train import train

    options = {} if args.epochs is None else {"epochs": args.epochs}
    train(args.dataset, args.out, seed=args.seed, threads=args.threads, minutes=args.minutes, preprocess=args.preprocess, **options)
    print(f"{args.out}: trained; curve and log beside it")


def _track(args: argparse.Namespace) -> None:
    from maris_vision.datasets.track_video import track_scene
    from maris_vision.perception.tracker import TrackerConfig

    records = track_scene(args.dataset, args.scene, args.video, TrackerConfig.with_switches(**_switches(args)))
    errors = sorted(r["translation_error_mm"] for r in records if r["translation_error_mm"] is not None and r["state"] == "tracking")
    median = f"{errors[len(errors) // 2]:.1f} mm" if errors else "n/a"
    print(f"{args.video}: {len(records)} frames, {len(errors)} tracking, median translation error {median}")


def _bench(args: argparse.Namespace) -> None:
    from maris_vision import bench

    bench.run(Path(args.out), frames=args.frames, only=tuple(args.only or bench.SECTIONS), grasp_trials=args.grasp_trials, grasp_dir=args.grasp_dir)


def seed_type(text: str) -> int:
    """A seed: a non-negative integer (numpy's generators take no negative seeds)."""
    try:
        seed = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, not {text!r}") from None
    if seed < 0:
        raise argparse.ArgumentTypeError(f"seed must be a non-negative integer, not {seed}")
    return seed


def _serve(args: argparse.Namespace) -> None:
    import faulthandler
    import signal

    faulthandler.register(signal.SIGUSR1, all_threads=True)  # `kill -USR1` shows where a stuck service is
    from maris_vision.service.config import load_config
    from maris_vision.service.recorder import Recorder
    from maris_vision.service.server import ready_line, serve
    from maris_vision.service.sources import ReplaySource, make_source

    source = None if args.source is None else make_source(args.source, rate_hz=args.rate, loop=args.loop, encoding=args.encoding)
    rig = str(source.rig_path.resolve()) if isinstance(source, ReplaySource) else None  # replayed images come with their own cameras
    config = load_config(args.config, bind=args.bind, keys=None if args.keys is None else str(args.keys.resolve()), rig=rig)
    recorder = None
    if args.record or args.foxglove is not None:
        from maris_vision.rig import StereoRig

        recorder = Recorder(StereoRig.load(config.rig), args.record, args.foxglove)
    serve(config, source=source, recorder=recorder, on_ready=lambda service: print(ready_line(service), flush=True))


def _listen(args: argparse.Namespace) -> None:
    import zmq

    from maris_vision.service import protocol
    from maris_vision.service.client import PoseSubscriber
    from maris_vision.service.config import load_config
    from maris_vision.service.listen import listen
    from maris_vision.service.security import ClientCurve

    config = load_config(args.config)
    curve = None if args.server_key is None else ClientCurve.load(args.server_key, args.client_key)
    topics = (protocol.TOPIC_POSE, protocol.TOPIC_HEARTBEAT, protocol.TOPIC_REJECTED)
    context = zmq.Context()
    subscriber = PoseSubscriber(context, f"tcp://{args.host}:{args.port or config.ports.poses}", curve, topics)
    try:
        seen = listen(subscriber, count=args.count, duration_s=args.duration)
    except KeyboardInterrupt:
        seen = None
    finally:
        subscriber.socket.close(linger=0)
        context.term()
    if seen == 0:
        raise MarisError(f"no pose received from {args.host}:{args.port or config.ports.poses}")


def _keys(args: argparse.Namespace) -> None:
    from maris_vision.service.security import generate_keys

    for path in generate_keys(args.out):
        print(path)


def _grasp(args: argparse.Namespace) -> None:
    from maris_vision.sim.trials import run_trials

    summary = run_trials(args.trials, args.seed, args.water, args.out, pose_source=args.pose_source, video=args.video,
                         workers=args.workers, ray_address=args.ray, current_max_m_s=args.current, default_scene=args.default_scene,
                         resume=args.resume)  # fmt: skip
    t = summary["time_to_grasp_s"]
    mean = "-" if t["mean"] is None else f"{t['mean']:.1f} s"
    print(f"{summary['trials']} trials: success {100 * summary['success_rate']:.1f} %, mean time to grasp {mean}; "
          f"lift and hold: {summary['in_hand_confident_wrong']} confident but wrong poses of {summary['in_hand_frames']}; "
          f"{args.out / 'summary.json'}, {args.out / 'report.md'}")  # fmt: skip


# The tracker's ablation switches, TrackerConfig's boolean fields (a test holds this table to them): name -> (default, what
# the flag does). A switch on by default is turned off by --no-NAME, one off by default turned on by --NAME.
ABLATION_FLAGS = {
    "arm_mask": (True, "do not mask the arm"),
    "segnet": (True, "track with colour histograms, not the network"),
    "fuse_histograms": (True, "the network's evidence alone, without the colour histograms"),
    "preprocess": (False, "lighting preprocessing of the ROIs (off by default: it measured worse)"),
    "depth": (True, "no stereo depth modality"),
    "remember_orientation": (True, "predict the orientation from the last estimate, not the world-frame memory"),
    "follow_rivals": (True, "do not follow the hypotheses a lock beat and compare them with the track"),
    "in_hand": (True, "no in-hand mode: the object is tracked as resting while the closed gripper holds it"),
}


def _add_switches(parser: argparse.ArgumentParser) -> None:
    """The tracker's ablation switches."""
    for name, (default, text) in ABLATION_FLAGS.items():
        flag = f"--{'no-' if default else ''}{name.replace('_', '-')}"
        parser.add_argument(flag, dest=name, action="store_const", const=not default, default=None, help=f"tracker ablation: {text}")


def _parallel_arguments(parser: argparse.ArgumentParser, workers_help: str, jobs: str) -> None:
    """--workers (local processes) and --ray (a cluster) for a command that runs its `jobs` in parallel."""
    parser.add_argument("--workers", type=int, default=1, help=workers_help)
    parser.add_argument("--ray", metavar="ADDRESS", help=f"run {jobs} on a Ray cluster (an address, 'auto', or 'local')")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of `maris` and its sub-commands."""
    parser = argparse.ArgumentParser(prog="maris", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True)

    render = sub.add_parser("render", help="render one stereo view, or the contact sheet of the default scene")
    render.add_argument("--world", default="pool", help="world name under render/worlds/ or a path (default: pool)")
    render.add_argument("--water", default="coastal", help="water class (clear, coastal, turbid, extreme) or a YAML path")
    render.add_argument("--objects", nargs="+", default=["pipe_orange"], help="object names or mesh paths")
    render.add_argument("--seed", type=seed_type, default=0)
    render.add_argument("--lighting", choices=("static", "dynamic"), default="static")
    render.add_argument("--out", help="output directory (a .png path with --contact-sheet)")
    render.add_argument("--contact-sheet", action="store_true", help="the default scene in every water class, one picture")
    render.set_defaults(func=_render)

    calib = sub.add_parser("calib", help="calibrate the rig from rendered underwater ChArUco views")
    calib.add_argument("--out", default="out/calib", help="directory for the rig file, camera_info and report")
    calib.add_argument("--water", default="coastal")
    calib.add_argument("--world", default="pool")
    calib.add_argument("--views", type=int, default=30, help="board poses to render")
    calib.add_argument("--seed", type=seed_type, default=0)
    calib.set_defaults(func=_calib)

    rig = sub.add_parser("rig", help="check a rig file and print its summary")
    rig.add_argument("path", type=Path)
    rig.set_defaults(func=_rig)

    dataset = sub.add_parser("dataset", help="generate and check BOP-stereo datasets").add_subparsers(dest="dataset_command", required=True)
    generate = dataset.add_parser("generate", help="render a dataset spec (resumes: finished scenes are skipped)")
    generate.add_argument("spec", help="spec file, or a name under datasets/ (smoke, train, test)")
    generate.add_argument("--out", required=True, type=Path, help="dataset directory")
    _parallel_arguments(generate, "renderer processes (one per core is best)", "scenes")
    generate.set_defaults(func=_dataset_generate)
    check = dataset.add_parser("check", help="verify a dataset's integrity and print a summary")
    check.add_argument("dir", type=Path)
    check.set_defaults(func=_dataset_check)

    matrix = sub.add_parser("matrix", help="evaluation matrices: worlds x water classes x object groups (datasets/matrix_*.yaml)")
    matrix_sub = matrix.add_subparsers(dest="matrix_command", required=True)
    matrix_generate = matrix_sub.add_parser("generate", help="render every cell of a matrix (resumes: finished scenes are skipped)")
    matrix_generate.add_argument("matrix", help="matrix file, or a name under datasets/ (matrix_val, matrix_test)")
    matrix_generate.add_argument("--out", required=True, type=Path, help="directory: one dataset per cell")
    _parallel_arguments(matrix_generate, "renderer processes (one per core is best)", "scenes")
    matrix_generate.set_defaults(func=_matrix_generate)
    matrix_eval = matrix_sub.add_parser("eval", help="evaluate a method on every cell of a generated matrix and report (resumes by cell)")
    matrix_eval.add_argument("dir", type=Path, help="directory from `maris matrix generate`")
    matrix_eval.add_argument("--out", required=True, type=Path, help="report directory")
    matrix_eval.add_argument("--method", default="tracker", help="registered method name (tracker, icp-baseline)")
    _add_switches(matrix_eval)
    _parallel_arguments(matrix_eval, "evaluation processes, scenes in parallel (one per core)", "scenes")
    matrix_eval.set_defaults(func=_matrix_eval)

    evaluation = sub.add_parser("eval", help="run a method over a dataset as it would run live, and report")
    evaluation.add_argument("dataset", nargs="?", type=Path, help="dataset directory")
    evaluation.add_argument("--out", type=Path, help="report directory")
    evaluation.add_argument("--method", default="tracker", help="registered method name (tracker, icp-baseline)")
    _add_switches(evaluation)
    evaluation.add_argument("--scenes", type=int, nargs="+", help="evaluate only these scene ids")
    evaluation.add_argument("--limit", type=int, help="evaluate at most N frames")
    evaluation.add_argument("--compare", nargs=2, metavar=("OUT_A", "OUT_B"), help="print two reports side by side")
    evaluation.set_defaults(func=_eval)

    training = sub.add_parser("train", help="train the segmentation network on a rendered dataset")
    training.add_argument("--dataset", required=True, type=Path, help="BOP-stereo dataset with a train split")
    training.add_argument("--out", required=True, type=Path, help="weights file (.pt); the curve and log go beside it")
    training.add_argument("--epochs", type=int, default=None, help="default: the committed weights' setting")
    training.add_argument("--seed", type=seed_type, default=0)
    training.add_argument("--threads", type=int, default=1, help="torch threads (the committed weights: 1; results depend on it)")
    training.add_argument("--minutes", type=float, help="stop after this many minutes")
    training.add_argument("--preprocess", action="store_true",
                          help="train on lighting-preprocessed input (the weights record it; the tracker then reads its input the same way)")
    training.set_defaults(func=_train)

    track = sub.add_parser("track", help="track one dataset scene and write a video with the outline and arm mask")
    track.add_argument("dataset", type=Path, help="dataset directory")
    track.add_argument("--scene", type=int, required=True)
    track.add_argument("--video", type=Path, required=True, help="output .mp4")
    _add_switches(track)
    track.set_defaults(func=_track)

    serve = sub.add_parser("serve", help="run the tracker as a pose service over ZeroMQ (docs/protocol.md)")
    serve.add_argument("--config", type=Path, help="service config (default: service/default.yaml)")
    serve.add_argument("--source", help="built-in frames: replay:DATASET_DIR[:SCENE] or sim[:SPEC] (default: clients only)")
    serve.add_argument("--rate", type=float, help="source frame rate in Hz (default: its camera rate)")
    serve.add_argument("--loop", action="store_true", help="repeat the source's frames forever")
    serve.add_argument("--encoding", choices=("rgb8", "png", "jpeg"), default="rgb8", help="how the source encodes its images")
    serve.add_argument("--bind", help="address to bind (default: the config's, 127.0.0.1); off loopback needs --keys")
    serve.add_argument("--keys", type=Path, help="directory from `maris keys generate` (enables CurveZMQ)")
    serve.add_argument("--record", type=Path, metavar="FILE.mcap", help="record images, masks, poses and status to MCAP")
    serve.add_argument("--foxglove", type=int, nargs="?", const=8765, metavar="PORT", help="Foxglove WebSocket bridge (default port 8765)")
    serve.set_defaults(func=_serve)

    listening = sub.add_parser("listen", help="print the poses a running service publishes, and their rate")
    listening.add_argument("--host", default="127.0.0.1")
    listening.add_argument("--port", type=int, help="the service's poses port (default: the config's)")
    listening.add_argument("--config", type=Path, help="service config to take the port from (default: service/default.yaml)")
    listening.add_argument("--count", type=int, help="stop after N poses")
    listening.add_argument("--duration", type=float, help="stop after S seconds")
    listening.add_argument("--server-key", type=Path, help="the server's public key (server.key) for CurveZMQ")
    listening.add_argument("--client-key", type=Path, help="this client's secret key (client.key_secret); default: a fresh pair")
    listening.set_defaults(func=_listen)

    keys = sub.add_parser("keys", help="CurveZMQ keys for the pose service").add_subparsers(dest="keys_command", required=True)
    keys_generate = keys.add_parser("generate", help="write a server and a client key pair")
    keys_generate.add_argument("--out", type=Path, required=True, help="directory for the keys")
    keys_generate.set_defaults(func=_keys)

    grasp = sub.add_parser("grasp", help="closed-loop grasp trials in simulation: vision, TPC, dynamics, judged by physics")
    grasp.add_argument("--trials", type=int, default=1)
    grasp.add_argument("--seed", type=seed_type, default=0)
    grasp.add_argument("--water", default="random", help="clear, coastal, turbid, extreme, or random (clear/coastal/turbid)")
    grasp.add_argument("--out", type=Path, required=True, help="directory for summary.json, report.md, trials/, videos")
    grasp.add_argument("--pose-source", choices=("service", "inproc", "truth"), default="service",
                       help="service: a maris serve process over loopback (default); inproc: the tracker here; truth: ground truth")  # fmt: skip
    grasp.add_argument("--current", type=float, default=0.3, help="largest current speed drawn (m/s)")
    grasp.add_argument("--video", action="store_true", help="an MP4 per trial: external view and the tracker's view")
    grasp.add_argument("--default-scene", action="store_true", help="one trial on the default scene (the orange pipe in the middle of the view)")
    _parallel_arguments(grasp, "trial processes (one per core)", "trials")
    grasp.add_argument("--resume", action="store_true", help="keep the trials an earlier, interrupted run left in --out (same spec and pose source)")
    grasp.set_defaults(func=_grasp)

    bench = sub.add_parser("bench", help="measure the project's figures and write docs/benchmarks.md")
    bench.add_argument("--out", default="docs/benchmarks.md")
    bench.add_argument("--frames", type=int, default=40)
    bench.add_argument("--only", nargs="+", metavar="SECTION",
                       help="measure only these sections (dataset, tracker, rendering, calibration, arm_mask, service, service_soak, tpc, grasp_truth, grasp)")
    bench.add_argument("--grasp-trials", type=int, default=100, help="trials in each grasp section")
    bench.add_argument("--grasp-dir", type=Path, help="keep the grasp trials' records here and resume from those an interrupted run left")
    bench.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `maris` console script."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    logging.getLogger("OpenGL").setLevel(logging.WARNING)  # PyOpenGL announces its optional accelerator
    try:
        args.func(args)
    except MarisError as exc:
        print(f"maris: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
