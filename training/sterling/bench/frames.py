"""What the frame-measurement tools (bench/dense_agreement.py, bench/novelty_scores.py) share: their
common options and running a measurement over rendered frames of a world with a progress bar."""
import argparse
import json
import os
import sys


def frame_tool_parser(doc, model_help, world, frames):
    """An ArgumentParser with --model, --robot, --world, --frames, --seed, --threads, --out."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--model", required=True, help=model_help)
    ap.add_argument("--robot", default="spot")
    ap.add_argument("--world", default=world)
    ap.add_argument("--frames", type=int, default=frames)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", help="JSON file for the numbers")
    return ap


def run_frame_tool(args, measure, needs=None):
    """Loads the exported model of `args`, refuses it when `needs(meta)` returns a reason, then
    returns measure(model, meta, robot, world, frames, seed, progress) with a progress bar, the model's
    path added; the result is written to args.out (atomically) when given."""
    from tqdm import tqdm

    from ..export import check_exported
    from ..io import atomic_write_text
    from ..jobs import start_process
    from ..robot import load_robot
    from ..sim.world import World
    from ..threads import set_torch_threads

    start_process()  # run as a script (bench/), not through `python3 -m sterling`, which applies it
    set_torch_threads(args.threads)
    model, meta = check_exported(args.model)
    why = needs(meta) if needs else None
    if why:
        sys.exit(f"{args.model}: {why}")
    bar = tqdm(total=args.frames, desc="frames", unit="frame", disable=not sys.stderr.isatty())
    result = measure(model, meta, load_robot(args.robot), World(args.world), args.frames, args.seed,
                     progress=lambda k, n: bar.update(1))
    bar.close()
    result["model"] = os.path.abspath(args.model)
    if args.out:
        atomic_write_text(args.out, json.dumps(result, indent=1))
    return result
