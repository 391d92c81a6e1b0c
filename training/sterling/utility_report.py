"""fit-utility's held-out check: the linear tier targets it measures against, the costs per operator
tier and per true terrain (simulated shards), the gaps between adjacent tiers, the separation check
and the printed table. Plain numpy on costs and tiers (no torch): sterling.utility fits the heads."""
import numpy as np


def tier_targets(n_tiers):
    """The linear cost of each tier: i / (n - 1), 0 for the most preferred."""
    return np.arange(n_tiers, dtype=np.float64) / max(n_tiers - 1, 1)


def default_min_gap(n_tiers):
    """Half the spacing of the linear tier targets."""
    return 0.5 / max(n_tiers - 1, 1)


def pairwise_agreement(costs, tiers, max_pairs=200000, seed=0):
    """Fraction of patch pairs from different tiers whose costs are ordered like their tiers."""
    rng = np.random.default_rng(seed)
    n = len(costs)
    if n == 0:
        return float("nan")
    a, b = rng.integers(0, n, max_pairs), rng.integers(0, n, max_pairs)
    sel = tiers[a] != tiers[b]
    a, b = a[sel], b[sel]
    if len(a) == 0:
        return float("nan")
    return float(np.mean((costs[a] < costs[b]) == (tiers[a] < tiers[b])))


def cost_stats(c):
    c = np.asarray(c, np.float64)
    if len(c) == 0:
        return {"n": 0, "mean": None, "std": None, "p5": None, "p95": None}
    return {"n": int(len(c)), "mean": float(c.mean()), "std": float(c.std()), "p5": float(np.percentile(c, 5)),
            "p95": float(np.percentile(c, 95))}


def tier_rows(costs, tiers, prefs):
    """Per operator tier: its clusters, their majority terrains, the linear target and cost stats."""
    ranked = prefs["tiers"]
    maj = prefs.get("tiers_majority_terrain") or [None] * len(ranked)
    targets = tier_targets(len(ranked))
    return [{"tier": i, "clusters": list(map(int, cl)), "terrains": sorted(set(maj[i])) if maj[i] else None,
             "target": float(targets[i]), **cost_stats(costs[tiers == i])} for i, cl in enumerate(ranked)]


def tier_gaps(rows):
    """Mean of each tier minus the mean of the previous tier that has held-out patches."""
    present = [r for r in rows if r["n"]]
    return [{"tiers": [a["tier"], b["tier"]], "gap": b["mean"] - a["mean"]} for a, b in zip(present, present[1:])]


def terrain_rows(costs, labels, names, prefs):
    """Per true terrain (simulator labels): its tier in the majority-terrain ranking and cost stats."""
    rank_t = {}
    for i, tier in enumerate(prefs.get("tiers_majority_terrain") or []):
        for name in tier:
            rank_t[name] = min(rank_t.get(name, i), i)
    rows = []
    for lab in np.unique(labels[labels >= 0]):
        name = names[int(lab)]
        rows.append({"terrain": name, "tier": rank_t.get(name), **cost_stats(costs[labels == lab])})
    return sorted(rows, key=lambda r: (r["tier"] is None, r["tier"] or 0, r["mean"]))


def format_cost(v, width=6):
    return f"{v:{width}.3f}" if isinstance(v, float) else f"{'-':>{width}}"


def format_report(report):
    """The held-out cost table (operator tiers, then true terrains when known), as text."""
    gaps = {g["tiers"][1]: g["gap"] for g in report["tier_gaps"]}
    lines = [f"held-out costs of the {report['head']} head ({report['heldout_samples']} patches from "
             f"{report['heldout']}); required tier gap {report['min_tier_gap']:.3f}",
             f"{'tier':>4}  {'clusters':<12} {'majority terrain':<28} {'target':>6} {'n':>6} {'mean':>6} {'std':>6} "
             f"{'p5':>6} {'p95':>6} {'gap':>6}"]
    for r in report["tiers"]:
        lines.append(f"{r['tier']:>4}  {','.join(map(str, r['clusters'])):<12} {','.join(r['terrains'] or ['-']):<28.28} "
                     f"{r['target']:6.3f} {r['n']:>6} {format_cost(r['mean'])} {format_cost(r['std'])} {format_cost(r['p5'])} "
                     f"{format_cost(r['p95'])} {format_cost(gaps.get(r['tier']))}")
    if report.get("terrains"):
        lines.append("by true terrain (simulator labels; tier of the clusters it is the majority of):")
        lines.append(f"{'terrain':<28} {'tier':>4} {'n':>6} {'mean':>6} {'std':>6} {'p5':>6} {'p95':>6}")
        for r in report["terrains"]:
            tier = "-" if r["tier"] is None else str(r["tier"])
            lines.append(f"{r['terrain']:<28.28} {tier:>4} {r['n']:>6} {format_cost(r['mean'])} {format_cost(r['std'])} "
                         f"{format_cost(r['p5'])} {format_cost(r['p95'])}")
    return "\n".join(lines)


def separation_problems(report):
    """Messages for adjacent tiers whose held-out means are closer than min_tier_gap ([] = fine)."""
    need = report["min_tier_gap"]
    if need <= 0:
        return []
    rows = {r["tier"]: r for r in report["tiers"]}
    present = [r for r in report["tiers"] if r["n"]]
    if len(present) < 2:
        return [f"the held-out patches fall in only tier(s) {[r['tier'] for r in present]}: the separation "
                "of the tiers cannot be checked"]

    def name(t):
        r = rows[t]
        return f"tier {t} (clusters {','.join(map(str, r['clusters']))}" + \
            (f"; {', '.join(r['terrains'])})" if r["terrains"] else ")")

    return [f"{name(g['tiers'][0])} mean {rows[g['tiers'][0]]['mean']:.3f} -> {name(g['tiers'][1])} mean "
            f"{rows[g['tiers'][1]]['mean']:.3f}: gap {g['gap']:.3f}" for g in report["tier_gaps"] if g["gap"] < need]
