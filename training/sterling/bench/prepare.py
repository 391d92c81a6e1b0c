"""The benchmark's preparation: the learned methods' models, trained once per seed on the same campus
data (never per environment), for every ranking the environments ask for."""
import dataclasses
import logging
import os
import signal
import subprocess
import sys

from ..io import StepFailed
from ..pipeline import export_tiers
from ..sim.world import World
from ..utility import TierSeparationError
from .config import BENCHMARK_METHODS, method_list_problem, ranking_of, terrain_order

log = logging.getLogger("sterling.benchmark")


@dataclasses.dataclass(frozen=True)
class NoModel:
    """In place of a model path: the preparation refused to make this method's model for this ranking
    and seed (fit-utility's tier check, as a user would be refused). Its trials are run as failures
    ("no_model") and the report names it, so one refusal does not stop the other methods and seeds."""
    method: str
    seed: int
    ranking: str
    reason: str


def missing_models(models):
    """The distinct NoModel entries of a prepare_models result, by seed, method and ranking."""
    return sorted({m for m in models.values() if isinstance(m, NoModel)}, key=lambda m: (m.seed, m.method, m.ranking))


def rankings_of(envs, all_envs=None):
    """{ranking id: ranking text} of the distinct rankings of `envs`. The ids (r0, r1, ... in order of
    first appearance) name the prepared preferences, utilities and models in the work folder, so they
    are numbered over `all_envs` (the whole benchmark config) when given: a run of a subset
    (`--envs "6 (b)"`) must not call 6 (b)'s ranking r0 and reuse the models fitted to Env. 1's."""
    orders = {}  # (world, variant) -> ranking text: each world file is read once

    def order_of(env):
        key = (env.world, env.variant)
        if key not in orders:
            orders[key] = terrain_order(ranking_of(World(env.world), env.variant))
        return orders[key]

    ids = {}
    for env in (all_envs or []) + list(envs):
        ids.setdefault(order_of(env), f"r{len(ids)}")
    wanted = {order_of(env) for env in envs}
    return {rid: order for order, rid in ids.items() if order in wanted}


def prepare_models(cfg, train_paths, val_paths, work, rankings, reuse=None, other_train=None, other_val=None):
    """Trains / clusters / ranks / fits / exports what the methods need, once per seed of cfg.seeds
    (in work/seed<k>); returns {(method, ranking_text, seed): model path, or NoModel when a step refused
    it}. Reuses what is already there (the steps are the CLI's); `reuse` {method: run folder} applies
    to the first seed. A step that fails otherwise raises io.StepFailed; a method listed without what it needs, ValueError."""
    problem = method_list_problem(cfg.methods, BENCHMARK_METHODS)
    if problem:  # before any training: an ablation found missing later would waste the seeds before it
        raise ValueError(f"benchmark: {problem}")
    models = {}
    for i, seed in enumerate(cfg.seeds):
        got = _prepare_seed(cfg, train_paths, val_paths, os.path.join(work, f"seed{seed}"), rankings, seed,
                            other_train, other_val,
                            (reuse or {}) if i == 0 else {})
        models.update({(m, order, seed): path for (m, order), path in got.items()})
    return models


def _run_step(argv):
    """`python3 -m sterling ARGV` in its own process; its exit code. Stopped (Ctrl-C, SIGTERM), the
    step gets the same signal and up to 60 s to unwind (its temporary files removed) before this
    process goes on stopping; subprocess.run would SIGKILL it after 0.25 s."""
    proc = subprocess.Popen([sys.executable, "-m", "sterling", *argv])
    try:
        return proc.wait()
    except KeyboardInterrupt as exc:
        proc.send_signal(getattr(exc, "signum", signal.SIGINT))
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        raise


def _prepare_seed(cfg, train_paths, val_paths, work, rankings, seed, other_train, other_val, reuse):
    models = {}

    def run(argv, out, refusal=None):
        # Each step is the user's command, run as they would run it (a separate process: the same
        # defaults (sterling.pipeline's, under config/training.yaml), messages and exit codes, the
        # step's memory and threads gone when it ends, and no import of the CLI from here).
        # `refusal` (exit code, what it means): that exit is a refused model, returned as the
        # reason; any other failure raises.
        if os.path.exists(out):
            log.info("benchmark: reusing %s", out)
            return None
        log.info("benchmark: sterling %s", " ".join(argv))
        rc = _run_step(argv)
        if refusal and rc == refusal[0] and not os.path.exists(out):
            log.error("benchmark: seed %d: `sterling %s` refused: %s; its trials count as failures (no model)",
                      seed, argv[0], refusal[1])
            return f"{argv[0]} refused: {refusal[1]}"
        if rc != 0 or not os.path.exists(out):
            raise StepFailed(f"benchmark: `python3 -m sterling {' '.join(argv)}` failed (exit {rc}); its error is above")
        return None

    def refused_by(of_method, order):
        """The NoModel of `of_method`'s model for `order` in this seed, when the preparation refused it."""
        got = models.get((of_method, order))
        return got if isinstance(got, NoModel) else None

    separation = (TierSeparationError.EXIT_CODE, "the held-out costs do not separate adjacent operator tiers "
                                                 "(fit-utility's log above has the tier means)")

    data = list(train_paths)
    for method in cfg.methods:
        if method == "geometric":
            continue
        if method in ("sterling", "ser"):
            run_dir = reuse.get(method) or os.path.join(work, "runs", method)
            model_pt = os.path.join(run_dir, "model.pt")
            # An interrupted preparation left its checkpoint: continue it (train refuses a fresh run
            # over an earlier one).
            resume = ["--resume"] if os.path.exists(os.path.join(run_dir, "checkpoint.pt")) else []
            run(["train", *data, *(["--val", *val_paths] if val_paths else []), "--out", run_dir, "--method", method,
                 "--epochs", str(cfg.epochs), "--seed", str(seed), *resume], model_pt)
            cl = os.path.join(work, "clusters", method)
            run(["cluster", "--model", model_pt, "--data", *data, "--out", cl], os.path.join(cl, "clusters.yaml"))
            for rid, order in rankings.items():
                prefs = os.path.join(cl, f"preferences_{rid}.yaml")
                run(["rank", "--clusters", cl, "--order-terrains", order, "--out", prefs], prefs)
                util = os.path.join(work, "utility", f"{method}_{rid}.pt")
                # The baseline is benchmarked even when its clusters cannot separate the tiers (SE-R-like
                # often merges terrains); STERLING is held to fit-utility's check like a user would be.
                gap = ["--min-tier-gap", "0"] if method == "ser" else []
                refused = run(["fit-utility", "--model", model_pt, "--clusters", cl, "--preferences", prefs,
                               "--data", *data, *(["--val", *val_paths] if val_paths else []), *gap, "--out", util],
                              util, separation)
                if refused:
                    models[(method, order)] = NoModel(method, seed, order, refused)
                    continue
                out = os.path.join(work, "models", f"{method}_{rid}.pt")
                run(["export", "--model", model_pt, "--utility", util, "--data", *data,
                     *(["--novelty-data", *val_paths] if val_paths else []), "--out", out], out)
                models[(method, order)] = out
        elif method == "sterling-tiers":
            run_dir = reuse.get("sterling") or os.path.join(work, "runs", "sterling")
            cl = os.path.join(work, "clusters", "sterling")
            if not os.path.exists(os.path.join(cl, "clusters.yaml")):
                raise ValueError("benchmark: sterling-tiers needs the sterling method's run and clusters (list it first)")
            for rid, order in rankings.items():
                out = os.path.join(work, "models", f"sterling-tiers_{rid}.pt")
                if not os.path.exists(out):
                    export_tiers(os.path.join(run_dir, "model.pt"), cl, os.path.join(cl, f"preferences_{rid}.yaml"),
                                 data, out)
                models[(method, order)] = out
        elif method == "sterling-novelty":  # STERLING's own exports, driven with novelty on
            for rid, order in rankings.items():
                out = os.path.join(work, "models", f"sterling_{rid}.pt")
                refused = refused_by("sterling", order)
                if refused:
                    models[(method, order)] = dataclasses.replace(refused, method=method)
                elif not os.path.exists(out):
                    raise ValueError("benchmark: sterling-novelty needs the sterling method's exports (list it first)")
                else:
                    models[(method, order)] = out
        elif method == "sterling-runtime":
            # One export (the first ranking's utility, with the clusters in its metadata); each
            # environment's ranking is applied to it at runtime, no model per ranking.
            rid = next(iter(rankings))
            util = os.path.join(work, "utility", f"sterling_{rid}.pt")
            first = refused_by("sterling", rankings[rid])
            if first:
                for order in rankings.values():
                    models[(method, order)] = NoModel(method, seed, order, f"its one utility: {first.reason}")
                continue
            if not os.path.exists(util):
                raise ValueError("benchmark: sterling-runtime needs the sterling method's run and utility (list it first)")
            run_dir = reuse.get("sterling") or os.path.join(work, "runs", "sterling")
            out = os.path.join(work, "models", "sterling-runtime.pt")
            run(["export", "--model", os.path.join(run_dir, "model.pt"), "--utility", util, "--data", *data,
                 *(["--novelty-data", *val_paths] if val_paths else []), "--out", out], out)
            for order in rankings.values():
                models[(method, order)] = out
        elif method == "supervised":
            for rid, order in rankings.items():
                out = os.path.join(work, "models", f"supervised_{rid}.pt")
                run(["train-cost", *data, *(["--val", *val_paths] if val_paths else []), "--method", "supervised",
                     "--order-terrains", order, "--out", out, "--epochs", str(cfg.cost_epochs), "--seed", str(seed)], out)
                models[(method, order)] = out
        elif method == "ganav":  # fully-supervised on the other domain's labelled shards only
            if not other_train:
                raise ValueError("benchmark: ganav needs the other domain's shards (--other-train, e.g. offroad)")
            for rid, order in rankings.items():
                out = os.path.join(work, "models", f"ganav_{rid}.pt")
                run(["train-cost", *other_train, *(["--val", *other_val] if other_val else []), "--method", "ganav",
                     "--order-terrains", order, "--out", out, "--epochs", str(cfg.cost_epochs), "--seed", str(seed)], out)
                models[(method, order)] = out
        elif method == "rca":
            out = os.path.join(work, "models", "rca.pt")
            run(["train-cost", *data, *(["--val", *val_paths] if val_paths else []), "--method", "rca", "--out", out,
                 "--epochs", str(cfg.cost_epochs),
                 "--seed", str(seed)], out)
            for order in rankings.values():
                models[(method, order)] = out
    return models


# --------------------------------------------------------------------------------------------------
# The run
