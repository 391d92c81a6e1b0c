"""What the subcommands share: argparse types, the progress bar, a config section with the options
applied over it, the bags of a list of files and folders."""
import argparse
import os


def progress_bar(total, desc):
    from ..progress import progress_bar as bar

    return bar(total, desc, unit="s")


class CountProgress:
    """A progress bar over a count of jobs (trials) whose instance is the runners' `progress(done,
    total)` callback; closes on leaving a `with` block, also when the run raises."""

    def __init__(self, total, desc, unit="trial"):
        self.bar = progress_bar(total, desc)
        if self.bar is not None:
            self.bar.unit = unit

    def __call__(self, done, total):
        if self.bar is not None:
            self.bar.n = done
            self.bar.refresh()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.close()


def parse_pose(text):
    import math

    try:
        x, y, yaw = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x,y,yaw_deg (m, m, deg), got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise argparse.ArgumentTypeError(f"expected x,y,yaw_deg (m, m, deg) with finite numbers, got {text!r}")
    return (x, y, math.radians(yaw))


def parse_seeds(text, keep_order=False):
    """'0,2,1' -> [0, 1, 2] (distinct, sorted), or with `keep_order` [0, 2, 1] (a seed given twice
    refused: evaluate's rows follow the order given); None when it is not comma-separated integers
    in [0, SEED_MAX]."""
    from ..config import SEED_MAX

    try:
        seeds = [int(k) for k in text.split(",")]
    except ValueError:
        return None
    if keep_order and len(set(seeds)) != len(seeds):
        return None
    if not keep_order:
        seeds = sorted(set(seeds))
    return seeds if all(0 <= k <= SEED_MAX for k in seeds) else None


def seeds_problem(text):
    """The error for a --seeds list parse_seeds refused."""
    from ..config import SEED_RANGE

    return f"--seeds must be comma-separated integers in {SEED_RANGE}, got {text!r}"


def seed_arg(text):
    """argparse type: a seed, an integer in [0, SEED_MAX]."""
    from ..config import SEED_MAX

    return count(0, SEED_MAX)(text)


def positive(text):
    """argparse type: a finite number > 0 (durations, scales, speeds)."""
    import math

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return v


def method_run(text):
    """argparse type of --reuse-run: METHOD=RUN_DIR -> (method, run folder)."""
    method, sep, run = text.partition("=")
    if not sep or not method.strip() or not run.strip():
        raise argparse.ArgumentTypeError(f"expected METHOD=RUN_DIR (e.g. sterling=runs/sterling), got {text!r}")
    return method.strip(), run.strip()


def count(lo, hi=None):
    """argparse type: an integer >= lo (and <= hi when given)."""
    what = f"an integer >= {lo}" if hi is None else f"an integer in [{lo}, {hi}]"

    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if v < lo or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return v

    parse.__name__ = what[3:]
    return parse


def from_config(args, name, build, overrides=()):
    """`build(section)` on the `name` section of --config with the command-line `overrides` applied
    (those not None); a bad value is a ConfigError naming the file and the section."""
    from ..config import load_section

    return load_section(args.config, name, build, {key: getattr(args, key, None) for key in overrides})[1]


def find_bags(paths):
    bags = []
    for p in paths:
        if os.path.isdir(p):
            for root, _, files in os.walk(p):
                bags += [os.path.join(root, f) for f in sorted(files) if f.endswith(".bag")]
        else:
            bags.append(p)
    return sorted(bags)
