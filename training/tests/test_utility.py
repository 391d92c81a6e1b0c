"""Cost heads of `fit-utility` on synthetic features (no simulation): the rank head's tier costs,
the paper head's calibration, the viewpoint term, the held-out tier check, the export contract."""
import json
import logging
import re

import numpy as np
import pytest
import torch
import yaml

from sterling import utility, utility_report
from sterling.models import CostCalibration, RankHead, UtilityHead, VisualEncoder

TIER_OF_CLUSTER = np.array([0, 0, 1, 2, 3, 4])  # 6 clusters, 5 tiers (clusters 0 and 1 tied)


def _unit(z):
    return (z / np.linalg.norm(z, axis=1, keepdims=True)).astype(np.float32)


def blobs(sizes, seed, noise=0.6, view_noise=0.05, dim=64):
    """Gaussian blobs around fixed unit centres (one per cluster) and a second, jittered viewpoint."""
    centres = _unit(np.random.default_rng(0).normal(size=(len(sizes), dim)))
    rng = np.random.default_rng(seed)
    cl = np.concatenate([np.full(n, c) for c, n in enumerate(sizes)])
    x = centres[cl] + noise / np.sqrt(dim) * rng.normal(size=(len(cl), dim))
    return _unit(x), _unit(x + view_noise / np.sqrt(dim) * rng.normal(size=x.shape)), cl


def costs(head, x):
    with torch.no_grad():
        return head(torch.from_numpy(x)).numpy()


# The rare last tier (cluster 5, 15 samples against 300-400) must not be ignored: tier balancing.
SIZES = [400, 300, 300, 300, 300, 15]


def test_rank_head_tier_costs_are_ordered_and_spread_over_0_1():
    xa, xb, cl = blobs(SIZES, seed=1)
    head = utility.fit_rank_head(xa, xb, TIER_OF_CLUSTER[cl], cl, 5, epochs=150, seed=0)
    hx, _, hcl = blobs([200] * 6, seed=2)  # held out
    means, _ = utility.tier_means(costs(head, hx), TIER_OF_CLUSTER[hcl], 5)
    targets = utility_report.tier_targets(5)
    assert np.all(np.diff(means) >= utility_report.default_min_gap(5)), means
    np.testing.assert_allclose(means, targets, atol=0.08)
    assert means[-1] > 0.9, means  # the rare tier reaches the top
    # The calibration sends the lowest / highest training tier mean to 0 / 1.
    train_means, _ = utility.tier_means(costs(head, xa), TIER_OF_CLUSTER[cl], 5)
    assert train_means.min() == pytest.approx(0.0, abs=0.02) and train_means.max() == pytest.approx(1.0, abs=0.02)


def test_balanced_weights_give_every_tier_and_its_clusters_equal_weight():
    tiers, cl = TIER_OF_CLUSTER[np.repeat(np.arange(6), SIZES)], np.repeat(np.arange(6), SIZES)
    w = utility.balanced_weights(tiers, cl)
    assert w.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(np.bincount(tiers, weights=w), 0.2)
    np.testing.assert_allclose(np.bincount(cl, weights=w)[:2], 0.1)


def test_paper_head_calibration_puts_tier_means_near_the_linear_targets():
    """Without the rare tier: the paper's pair loss is not tier-balanced, and on SIZES its utility
    does not separate the 15-sample bottom tier from the one above (no calibration can)."""
    xa, _, cl = blobs([300] * 6, seed=1, noise=0.4)
    head = utility.fit_paper_head(xa, TIER_OF_CLUSTER[cl], cl, 5, epochs=150, seed=0)
    hx, _, hcl = blobs([200] * 6, seed=2, noise=0.4)
    t = TIER_OF_CLUSTER[hcl]
    with torch.no_grad():
        raw = head.raw(torch.from_numpy(hx)).numpy()
    raw_means, _ = utility.tier_means(raw, t, 5)
    means, _ = utility.tier_means(costs(head, hx), t, 5)
    np.testing.assert_allclose(means, utility_report.tier_targets(5), atol=0.06)
    assert np.all(np.diff(means) > 0.15), means
    assert np.diff(raw_means).min() < 0.1, raw_means  # exp(-u) alone compresses some tiers together
    # The knots are the training tier means of exp(-u) (monotone), mapped to i / (n - 1).
    np.testing.assert_allclose(head.calibration.knots_y.numpy(), utility_report.tier_targets(5), atol=1e-6)
    assert np.all(np.diff(head.calibration.knots_x.numpy()) > 0)
    print("paper head held-out tier means, exp(-u):", raw_means.round(3), "calibrated:", means.round(3))


def test_isotonic_pools_tier_means_out_of_order():
    np.testing.assert_allclose(utility.isotonic([0.1, 0.5, 0.3, 0.9], [1, 1, 1, 2]), [0.1, 0.4, 0.4, 0.9])


def test_viewpoint_term_reduces_the_cost_disagreement_of_two_viewpoints():
    """Tier signal in 16 dimensions, viewpoint-specific nuisance in the other 48: with few samples the
    head can fit each viewpoint's nuisance; the agreement term makes it ignore it."""
    centres = np.random.default_rng(1).normal(size=(3, 16))

    def views(n, seed):
        rng = np.random.default_rng(seed)
        cl = rng.integers(0, 3, n)
        a = np.zeros((n, 64))
        a[:, :16] = centres[cl] + 0.5 * rng.normal(size=(n, 16))
        b = a.copy()
        a[:, 16:], b[:, 16:] = 0.5 * rng.normal(size=(n, 48)), 0.5 * rng.normal(size=(n, 48))
        return _unit(a), _unit(b), cl

    xa, xb, cl = views(100, 10)
    ta, tb, tcl = views(2000, 99)
    dis, means = {}, {}
    for w in (0.0, 1.0, 10.0):
        head = utility.fit_rank_head(xa, xb, cl, cl, 3, epochs=300, agreement_weight=w, seed=0)
        ca, cb = costs(head, ta), costs(head, tb)
        dis[w] = float(np.abs(ca - cb).mean())
        means[w] = utility.tier_means(ca, tcl, 3)[0]
    assert dis[1.0] < 0.9 * dis[0.0] and dis[10.0] < 0.7 * dis[0.0], dis
    for w in dis:  # and the tiers stay spread
        assert np.all(np.diff(means[w]) > 0.3), means
    print("held-out mean |cost(view a) - cost(view b)| by agreement weight:", dis)


def test_calibration_is_a_clamped_piecewise_linear_map():
    cal = CostCalibration(3)
    cal.set_knots([0.2, 0.3, 0.8], [0.0, 0.5, 1.0])
    c = torch.tensor([0.0, 0.2, 0.25, 0.3, 0.55, 0.8, 1.0])
    np.testing.assert_allclose(cal(c).numpy(), [0.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0], atol=1e-6)
    with pytest.raises(ValueError, match="distinct x"):
        cal.set_knots([0.2, 0.2], [0.0, 1.0])


# --- the held-out tier check --------------------------------------------------------------------------

PREFS = {"tiers": [[0], [1], [2]], "tiers_majority_terrain": [["cement_sidewalk"], ["grass"], ["bush"]]}


def _report(c, tiers):
    rows = utility_report.tier_rows(c, tiers, PREFS)
    return {"head": "rank", "heldout": "test", "heldout_samples": len(c),
            "min_tier_gap": utility_report.default_min_gap(3), "tiers": rows,
            "tier_gaps": utility_report.tier_gaps(rows), "terrains": []}


def test_tier_check_fails_on_random_features_and_labels():
    rng = np.random.default_rng(0)
    x, t = _unit(rng.normal(size=(600, 64))), rng.integers(0, 3, 600)
    head = utility.fit_rank_head(x, None, t, t, 3, epochs=50, seed=0)
    hx, ht = _unit(rng.normal(size=(600, 64))), rng.integers(0, 3, 600)
    problems = utility_report.separation_problems(_report(costs(head, hx), ht))
    assert problems and re.search(r"tier \d \(clusters \d; \w+\) mean 0\.\d+ -> tier \d", problems[0]), problems
    # Separated tiers pass; a tier without held-out patches is skipped, one tier alone is refused.
    ok = np.array([0.0, 0.5, 1.0])[ht] + 0.05 * rng.normal(size=600)
    assert utility_report.separation_problems(_report(ok, ht)) == []
    assert utility_report.separation_problems(_report(ok[ht != 1], ht[ht != 1])) == []
    assert "cannot be checked" in utility_report.separation_problems(_report(ok[ht == 1], ht[ht == 1]))[0]


@pytest.fixture
def tiny_inputs(tmp_path):
    """Two shards of noise patches (2 viewpoints per sample), an untrained encoder, 3 clusters, a ranking."""
    from sterling.data.extract import write_shard
    from sterling.train import TrainConfig, train

    rng = np.random.default_rng(0)
    names = ["cement_sidewalk", "grass", "bush"]
    for s in range(2):
        n = 60
        write_shard(str(tmp_path / "train" / f"s{s}.shard"),
                    {"samples": n, "patch_px": 64, "patch_m": 0.5, "terrain_names": names,
                     "streams": {"imu": {"rate": 200.0, "channels": 3, "bins": 5}}},
                    {"patches": rng.integers(0, 256, (2 * n, 64, 64, 3), dtype=np.uint8),
                     "patch_offsets": np.arange(0, 2 * n + 1, 2, dtype=np.int64),
                     "label": rng.integers(0, 3, n).astype(np.int16), "stamp": np.arange(n, dtype=np.float64),
                     "psd_imu": rng.random((n, 5, 3)).astype(np.float32)})
    model = train([str(tmp_path / "train")], str(tmp_path / "run"), TrainConfig(method="random", epochs=0),
                  progress=False)
    centres = _unit(rng.normal(size=(3, 64)))
    (tmp_path / "cl").mkdir()
    (tmp_path / "cl" / "clusters.yaml").write_text(yaml.safe_dump(
        {"k": 3, "centers": centres.tolist(),
         "clusters": [{"id": c, "size": 1, "image": "", "majority_terrain": names[c]} for c in range(3)]}))
    (tmp_path / "cl" / "preferences.yaml").write_text(yaml.safe_dump(
        {"k": 3, "order": "0>1>2", "tiers_majority_terrain": [[n] for n in names]}))
    return tmp_path, model


def test_fit_utility_fails_loudly_when_tiers_are_not_separated(tiny_inputs, monkeypatch, capsys, caplog):
    """Random tiers (each patch's cluster drawn at random): nothing to learn, so the held-out tier
    means coincide; fit-utility exits 3 (refused, not 1: failed) naming the tiers and their means and
    writes no file."""
    from sterling.cli import main

    root, model = tiny_inputs
    rng = np.random.default_rng(1)
    monkeypatch.setattr(utility, "assign_clusters", lambda feats, centers: rng.integers(0, 3, len(feats)))
    out = root / "u.pt"
    with caplog.at_level(logging.ERROR):
        rc = main(["fit-utility", "--model", model, "--clusters", str(root / "cl"), "--preferences",
                   str(root / "cl" / "preferences.yaml"), "--data", str(root / "train"), "--out", str(out),
                   "--epochs", "20"])
    assert rc == 3 == utility.TierSeparationError.EXIT_CODE
    assert not out.exists()
    msg = caplog.text
    assert "do not separate adjacent operator tiers" in msg
    assert re.search(r"tier \d \(clusters \d; \w+\) mean 0\.\d+ -> tier \d \(clusters \d; \w+\) mean", msg), msg
    assert "Tier means: tier 0 0." in msg and "Nothing written" in msg
    table = capsys.readouterr().out
    assert "the last 20% of each training shard" in table and "by true terrain" in table
    # --min-tier-gap 0 disables the check: the file is written, its report holds the table's numbers.
    rc = main(["fit-utility", "--model", model, "--clusters", str(root / "cl"), "--preferences",
               str(root / "cl" / "preferences.yaml"), "--data", str(root / "train"), "--out", str(out),
               "--epochs", "20", "--min-tier-gap", "0", "--head", "paper"])
    assert rc == 0 and out.exists()
    head, d = utility.load_utility(str(out))
    assert isinstance(head, UtilityHead) and d["head_type"] == "paper"
    assert [r["tier"] for r in d["report"]["tiers"]] == [0, 1, 2] and d["report"]["heldout_samples"] == 24
    json.dumps(d["report"], allow_nan=False)  # goes into the export's metadata.json


# --- export and old files -------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["rank", "paper"])
def test_fitted_heads_export_to_torchscript_within_0_1(kind, tmp_path):
    from sterling.export import export_model, load_exported

    xa, xb, cl = blobs([100] * 6, seed=1)
    t = TIER_OF_CLUSTER[cl]
    head = utility.fit_rank_head(xa, xb, t, cl, 5, epochs=5) if kind == "rank" else \
        utility.fit_paper_head(xa, t, cl, 5, epochs=5)
    torch.jit.script(head)
    torch.manual_seed(0)
    visual = VisualEncoder().eval()
    patches = np.random.default_rng(0).integers(0, 256, (16, 64, 64, 3), dtype=np.uint8)
    out = tmp_path / "m.pt"
    diff = export_model(visual, head, str(out), {"patch_px": 64, "patch_m": 0.5}, patches)
    assert diff < 1e-4
    m, _ = load_exported(str(out))
    with torch.no_grad():
        c = m(torch.from_numpy(patches).permute(0, 3, 1, 2).contiguous()).numpy()
    assert c.shape == (16,) and ((c >= 0) & (c <= 1)).all()
    # The calibration travels in the file: extreme features still give costs in [0, 1].
    s = torch.jit.script(head)
    with torch.no_grad():
        e = s(torch.randn(64, 64) * 100).numpy()
    assert ((e >= 0) & (e <= 1)).all()


def test_old_utility_files_load_with_the_same_costs(tmp_path):
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(64, 64), torch.nn.ReLU(), torch.nn.Linear(64, 1))
    state = {f"net.{k}": v for k, v in net.state_dict().items()}
    state.update(cost_lo=torch.tensor(0.05), cost_hi=torch.tensor(0.9))
    torch.save({"head": state, "order": "0>1", "report": {}}, tmp_path / "old.pt")
    head, d = utility.load_utility(str(tmp_path / "old.pt"))
    assert d["head_type"] == "paper"
    phi = torch.nn.functional.normalize(torch.randn(32, 64), dim=1)
    with torch.no_grad():
        c = torch.exp(-torch.nn.functional.softplus(net(phi)).squeeze(1))
        old = torch.clamp((c - 0.05) / (0.9 - 0.05 + 1e-9), 0.0, 1.0)
        np.testing.assert_allclose(head(phi).numpy(), old.numpy(), atol=1e-5)
    (tmp_path / "junk.pt").write_bytes(b"junk")
    with pytest.raises(ValueError, match="junk.pt: not a utility file"):
        utility.load_utility(str(tmp_path / "junk.pt"))
    torch.save({"head": state, "head_type": "fancy"}, tmp_path / "new.pt")
    with pytest.raises(ValueError, match="unknown head type 'fancy'"):
        utility.load_utility(str(tmp_path / "new.pt"))


def test_rank_head_file_round_trips(tmp_path):
    head = RankHead(n_knots=2)
    head.calibration.set_knots([0.1, 0.8], [0.0, 1.0])
    torch.save({"head": head.state_dict(), "head_type": "rank"}, tmp_path / "r.pt")
    loaded, _ = utility.load_utility(str(tmp_path / "r.pt"))
    phi = torch.randn(8, 64)
    with torch.no_grad():
        np.testing.assert_allclose(loaded(phi).numpy(), head(phi).numpy())


# --- baselines' normalisation ------------------------------------------------------------------------------

def test_baseline_costs_are_normalised_on_their_training_data():
    from sterling.baselines import normalisation

    order = "a>b>c"
    y = np.repeat([0.0, 0.5, 1.0], 100)
    c = np.concatenate([np.full(100, 0.3), np.full(100, 0.4), np.full(100, 0.6)]) + \
        np.random.default_rng(0).normal(0, 0.01, 300)
    lo, hi, what = normalisation(c, y, "supervised", order)
    assert "tier means" in what and lo == pytest.approx(0.3, abs=0.005) and hi == pytest.approx(0.6, abs=0.005)
    lo, hi, what = normalisation(np.linspace(0, 1, 101), y[:101], "rca", "")
    assert "percentile" in what and (lo, hi) == (pytest.approx(0.01), pytest.approx(0.99))
    head = RankHead()  # the baselines' head: the normalisation is its calibration
    head.calibration.set_knots([0.3, 0.6], [0.0, 1.0])
    s = torch.jit.script(head)
    phi = torch.randn(50, 64) * 10
    with torch.no_grad():
        out, raw = s(phi), head.raw(phi)
    assert ((out >= 0) & (out <= 1)).all()
    np.testing.assert_allclose(out.numpy(), np.clip((raw.numpy() - 0.3) / 0.3, 0, 1), atol=1e-6)


def test_supervised_error_is_weighted_per_preference_tier():
    from sterling.baselines import tier_weights

    order = "a=b=c=d>e>f"  # 4 terrains in tier 0, as the benchmark's sidewalks
    y = np.concatenate([np.zeros(400), np.full(100, 0.5), np.full(50, 1.0), [np.nan]]).astype(np.float32)
    w = tier_weights(y, "supervised", order)
    ok = np.isfinite(y)
    assert w[ok].mean() == pytest.approx(1.0)
    # every tier weighs the same in total, whatever its number of samples
    totals = [w[:400].sum(), w[400:500].sum(), w[500:550].sum()]
    np.testing.assert_allclose(totals, totals[0], rtol=1e-5)
    assert (tier_weights(y, "rca", "") == 1).all()
