"""Compares a benchmark's trials.csv, field by field (wall_s aside), with the committed Table 1 trials
of the same seed: Envs. 1-4 and 6 from {PREFIX}_seed{S}.csv (by default both trials_geomfix, for
geometric-only, fully-supervised and STERLING, and trials_geomfix_ser_rca, for SE-R-like and
RCA-like), Env. 5 from env5d/trials_env5_seed{S}.csv. Also prints each trial whose success differs.
Usage: compare.py TRIALS.csv SEED [PREFIX ...]"""
import collections
import csv
import os
import sys

D = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load(path):
    return {(r["env"], r["method"], r["trial"]): r for r in csv.DictReader(open(path))}


new, seed = load(sys.argv[1]), sys.argv[2]
prefixes = sys.argv[3:] or ["trials_geomfix", "trials_geomfix_ser_rca"]  # one run of all five methods: both files
old = {}
for prefix in prefixes:  # the demonstration is in each, the same trials
    old.update(load(os.path.join(D, f"{prefix}_seed{seed}.csv")))
old.update({k: v for k, v in load(os.path.join(D, "env5d", f"trials_env5_seed{seed}.csv")).items() if k[0] == "5"})
fields = [k for k in next(iter(new.values())) if k != "wall_s"]
same, success, worst = collections.Counter(), collections.Counter(), collections.defaultdict(float)
for key, r in sorted(new.items()):
    ref = old[key]
    same[key[1]] += all(r[f] == ref[f] for f in fields)
    success[key[1]] += r["success"] == ref["success"]
    if r["success"] != ref["success"]:
        print(f"Env. {key[0]} {key[1]} trial {key[2]}: success {r['success']} ({r['traversed']}), "
              f"committed {ref['success']} ({ref['traversed']})")
    worst[key[1]] = max(worst[key[1]], abs(float(r["length_m"]) - float(ref["length_m"])))
n = collections.Counter(k[1] for k in new)
for m in n:
    print(f"{m}: {n[m]} trials, {same[m]} identical field by field, {success[m]} with the same success, "
          f"largest length difference {worst[m]:.2f} m")
