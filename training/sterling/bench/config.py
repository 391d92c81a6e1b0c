"""The benchmark's configuration (config/benchmark.yaml): environments, methods, trials and seeds,
and each environment's ranking read from its world file. No torch, no ROS: `drive` imports it too."""
import dataclasses
from typing import List, Optional

import numpy as np

from ..config import ConfigError, Section, load_yaml, resolve_config

METHODS = ["geometric", "rca", "ser", "supervised", "sterling"]
# Table 1's GA-Nav row: fully-supervised on another, labelled domain (benchmark --other-train).
METHODS_OTHER_DOMAIN = ["ganav"]
# Not in Table 1: STERLING clusters costed linearly by tier (see TierHead), and the same costs from
# one model whose preference order is set at runtime (core.PreferenceOrder, the costmap nodelet's
# ~set_preference_order) to each environment's ranking; and STERLING's models with novelty scoring on
# (~costmap/novelty true: squares unlike every training feature cost ~costmap/novel_cost).
ABLATIONS = ["sterling-tiers", "sterling-runtime", "sterling-novelty"]
BENCHMARK_METHODS = METHODS + METHODS_OTHER_DOMAIN + ABLATIONS  # every method the benchmark can prepare and drive
# Each ablation is built from (or drives) the sterling method's run, clusters, utility or exports.
NEEDS = {a: "sterling" for a in ABLATIONS}


def method_list_problem(methods, known):
    """None, or what is wrong with a list of methods: one not in `known`, one listed twice, or an
    ablation listed without the method it is built from before it (NEEDS). Checked when the methods
    are read (config or --methods), before anything is prepared."""
    if not isinstance(methods, list) or not all(isinstance(m, str) for m in methods):
        return f"expected a list of method names, got {methods!r}"
    bad = [m for m in methods if m not in known]
    if bad:
        return f"unknown method {bad[0]!r} (known: {', '.join(known)})"
    if len(set(methods)) != len(methods):
        return f"a method is listed twice: {', '.join(methods)}"
    for i, m in enumerate(methods):
        need = NEEDS.get(m)
        if need and need not in methods[:i]:
            return f"{m} is built from the {need} method's run and exports: list {need} before it"
    return None



@dataclasses.dataclass
class EnvSpec:
    name: str       # column title, e.g. "6 (a)"
    world: str      # world file
    variant: str    # preference variant in the world's evaluation section
    # Position in the whole benchmark config: trial starts and simulator seeds derive from it, so a
    # run of a subset (`--envs`) drives from the same starts as the full run. None: its list position.
    index: Optional[int] = None


def env_slug(name):
    """An env's name as a file name part ("6 (a)" -> "6_a", its picture env_6_a.png)."""
    return "".join(c if c.isalnum() else "_" for c in name).strip("_").replace("__", "_")


def seed_list(d, default):
    """The `seeds` key of a config section (benchmark, hike): a non-empty list of distinct
    integers in [0, SEED_MAX] (training seeds), or `default` when the key is absent."""
    from ..config import SEED_MAX, SEED_RANGE

    seeds = d.raw("seeds", default)
    if not isinstance(seeds, list) or not seeds or not all(isinstance(k, int) and not isinstance(k, bool) and
                                                          0 <= k <= SEED_MAX for k in seeds) or len(set(seeds)) != len(seeds):
        raise d.error("seeds", f"a non-empty list of distinct integers in {SEED_RANGE} is required")
    return list(seeds)


@dataclasses.dataclass
class BenchmarkConfig:
    robot: str = "spot"
    trials: int = 5
    seeds: List[int] = dataclasses.field(default_factory=lambda: [0])
    min_traverse: float = 0.5        # m on a terrain before it counts as traversed
    time_per_metre: float = 4.0      # s of time limit per metre of straight-line distance
    time_extra: float = 30.0         # s added to the time limit
    envs: List[EnvSpec] = dataclasses.field(default_factory=list)
    methods: List[str] = dataclasses.field(default_factory=lambda: list(METHODS))
    epochs: int = 20                 # training epochs of the learned encoders (prepare step)
    cost_epochs: int = 20            # epochs of the supervised / RCA-like cost models

    @classmethod
    def load(cls, path=None):
        path = resolve_config(path or "benchmark")
        d = Section(load_yaml(path), path)
        seeds = seed_list(d, None if d.has("seeds") else [d.number("seed", 0, integer=True)])
        c = cls(robot=d.string("robot", "spot"), trials=d.number("trials", 5, lo=1, hi=1000, integer=True),
                seeds=seeds, min_traverse=d.number("min_traverse", 0.5, lo=0.0, hi=10.0),
                time_per_metre=d.number("time_per_metre", 4.0, lo=0.5), time_extra=d.number("time_extra", 30.0, lo=0.0),
                epochs=d.number("epochs", 20, lo=1, integer=True), cost_epochs=d.number("cost_epochs", 20, lo=1, integer=True))
        methods = d.raw("methods", list(METHODS))
        problem = method_list_problem(methods, BENCHMARK_METHODS)
        if problem:
            raise d.error("methods", problem)
        c.methods = list(methods)
        envs = d.raw("envs", None)
        if not isinstance(envs, list) or not envs:
            raise d.error("envs", "a non-empty list of {name, world, variant} is required")
        for i, e in enumerate(envs):
            if not isinstance(e, dict) or "world" not in e:
                raise d.error(f"envs[{i}]", "expected {name, world, variant (optional)}")
            es = Section(e, path, f"envs[{i}]")  # a misspelt key (`varient: b`) drove the default variant silently
            world = str(es.raw("world"))
            spec = EnvSpec(str(es.raw("name", world)), world, str(es.raw("variant", "default")), index=len(c.envs))
            es.reject_unknown()
            for o in c.envs:  # the table's columns and the pictures (env_SLUG.png) are by name
                if o.name == spec.name or env_slug(o.name) == env_slug(spec.name):
                    raise d.error(f"envs[{i}].name", f"{spec.name!r} names the same env (or picture, "
                                                     f"env_{env_slug(spec.name)}.png) as {o.name!r}; names must be distinct")
            c.envs.append(spec)
        d.reject_unknown()
        return c


def terrain_order(tiers):
    """[[a, b], [c]] -> 'a=b>c' (the ranking's text form used by rank/train-cost)."""
    return ">".join("=".join(t) for t in tiers)


def ranking_of(world, variant):
    if world.evaluation is None:
        raise ConfigError(world.path, "evaluation", "the world has no evaluation section (start, goal, preferences)")
    if variant not in world.evaluation.preferences:
        raise ConfigError(world.path, "evaluation.preferences",
                          f"no variant {variant!r} (has {', '.join(world.evaluation.preferences)})")
    return world.evaluation.preferences[variant]


def ground_truth_costs(world, tiers):
    """terrain id -> cost in [0, 1] (tier i of n -> i / (n - 1)); terrains not ranked cost 1."""
    n = len(tiers)
    rank = {name: i for i, tier in enumerate(tiers) for name in tier}
    return np.array([rank[name] / max(n - 1, 1) if name in rank else 1.0 for name in world.library.names], np.float32)

