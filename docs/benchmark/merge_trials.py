"""Merges benchmark trials.csv files of separate runs (same demonstration, starts and simulator
seeds per (env, seed, trial)) into one Table 1 with per-seed totals, judged at several thresholds.

    /usr/bin/python3 docs/benchmark/merge_trials.py A/trials.csv B/trials.csv:supervised C/trials.csv!5 ..."""
import csv, sys
from sterling.bench.trial import judge
from sterling.bench.plots import LABELS
from sterling.sim.world import World

# Each argument is a trials.csv, optionally with ":m1,m2" to take only those methods from it (and
# its demonstrations), e.g. results_s5_sup/trials.csv:supervised to leave out a superseded method,
# and with "!e1,e2" at the end to leave out those environments (a layout driven again elsewhere).
rows = []
for arg in sys.argv[1:]:
    arg, _, drop = arg.partition("!")
    p, _, only = arg.partition(":")
    keep = set(only.split(",")) | {"demonstration"} if only else None
    skip = set(drop.split(",")) if drop else set()
    rows += [dict(r, file=p) for r in csv.DictReader(open(p))
             if (keep is None or r["method"] in keep) and r["env"] not in skip]
envs = ["1", "2", "3", "4", "5", "6 (a)", "6 (b)"]
order = ["geometric", "ganav", "rca", "ser", "supervised", "sterling", "sterling-tiers"]
methods = [m for m in order if any(r["method"] == m for r in rows)]
seeds = sorted({int(r["seed"]) for r in rows if r["method"] != "demonstration"})
parse = lambda s: {k: float(v) for k, v in (x.split(":") for x in s.split(";") if x)}
ranks = {}
def rank_of(r):
    key = (r["world"], r["variant"])
    if key not in ranks:
        ranks[key] = World(r["world"]).evaluation.rank(r["variant"])
    return ranks[key]
demo = {}
for r in rows:
    if r["method"] == "demonstration":
        demo[(r["file"], r["env"], r["seed"], r["trial"])] = r
seen = set()
def table(thr):
    out = ["| Approach | " + " | ".join(envs) + " | total | per seed |", "|---|" + "---|" * (len(envs) + 2)]
    for m in methods:
        cells, tot, n, per = [], 0, 0, {s: 0 for s in seeds}
        for e in envs:
            rs = [r for r in rows if r["method"] == m and r["env"] == e]
            ok = 0
            for r in rs:
                key = (m, e, r["seed"], r["trial"])
                d = demo[(r["file"], e, r["seed"], r["trial"])]  # judged against its own run's demonstration
                res = {"reached": r["reached"] == "1", "distance_on": parse(r["distance_on"])}
                dm = {"reached": True, "distance_on": parse(d["distance_on"])}
                good = judge(res, dm, rank_of(r), thr)[0]
                ok += good
                per[int(r["seed"])] += good
            cells.append(f"{ok}/{len(rs)}" if rs else "-"); tot += ok; n += len(rs)
        have = {int(r["seed"]) for r in rows if r["method"] == m}
        ps = ", ".join(str(per[s]) if s in have else "-" for s in seeds)
        out.append(f"| {LABELS[m]} | " + " | ".join(cells) + f" | {tot}/{n} | {ps} |")
    return "\n".join(out)
print(f"seeds {', '.join(map(str, seeds))}; per seed: successes of 35 for seeds in that order\n")
print(table(0.5)); print("\nJudged with 1 m:\n"); print(table(1.0)); print("\nJudged with 2 m:\n"); print(table(2.0))
print("\n| Env. | demonstration: mean m per terrain (all seeds) |\n|---|---|")
for e in envs:
    ds = [r for k, r in demo.items() if k[1] == e]
    acc = {}
    for r in ds:
        for k, v in parse(r["distance_on"]).items():
            acc[k] = acc.get(k, 0) + v / len(ds)
    print(f"| {e} | " + ", ".join(f"{k} {v:.1f}" for k, v in sorted(acc.items(), key=lambda x: -x[1])) + " |")
