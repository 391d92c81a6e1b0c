"""The closed-loop benchmark: success judging, the ground-truth demonstration, the report (the
end-to-end trial of STERLING trained on the demo's data is test_end_to_end.py)."""
import csv
import os
import re
import subprocess

import numpy as np
import pytest

from sterling.bench.calibrate import choose_weight
from sterling.bench.config import BenchmarkConfig, ground_truth_costs, ranking_of, terrain_order
from sterling.bench.trial import best_tier, judge, trial_start
from sterling.config import ConfigError
from sterling.sim.world import World

PY = "/usr/bin/python3"


def run(*args):
    p = subprocess.run([PY, "-m", "sterling", *args], capture_output=True, text=True)
    if p.returncode != 0:
        raise AssertionError(f"sterling {' '.join(args)} exited {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}")
    return p


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_ranking_costs_and_judging_follow_the_world_file():
    w = World("env6")
    a, b = ranking_of(w, "a"), ranking_of(w, "b")
    names = w.library.names
    ca, cb = ground_truth_costs(w, a), ground_truth_costs(w, b)
    i = {n: k for k, n in enumerate(names)}
    assert ca[i["cement_sidewalk"]] == 0 < ca[i["grass"]] < ca[i["bush"]] == 1
    assert cb[i["grass"]] == cb[i["cement_sidewalk"]] == 0 and cb[i["bush"]] == 1  # 6 (b): grass = sidewalk
    assert terrain_order(b).startswith("cement_sidewalk=") and "=grass>" in terrain_order(b)
    rank = {n: k for k, t in enumerate(a) for n in t}
    demo = {"reached": True, "distance_on": {"cement_sidewalk": 20.0, "grass": 0.3}}
    assert best_tier(demo, rank, 0.5) == rank["cement_sidewalk"]
    ok = {"reached": True, "distance_on": {"cement_sidewalk": 20.0, "grass": 0.7}}
    assert judge(ok, demo, rank, 0.5) == (True, [])  # 0.4 m more grass than the demonstration: grazing
    assert judge(dict(ok, distance_on={"cement_sidewalk": 5.0, "grass": 12.0}), demo, rank, 0.5) == (False, ["grass"])
    assert not judge(dict(ok, reached=False), demo, rank, 0.5)[0]
    # Judged per terrain: a corner of rocks the demonstration grazed (1.1 m) does not allow crossing 12 m
    # of them, nor any bush (which the demonstration never touched).
    demo_rocks = {"reached": True, "distance_on": {"cement_sidewalk": 20.0, "marble_rocks": 1.1}}
    straight = {"reached": True, "distance_on": {"cement_sidewalk": 8.0, "marble_rocks": 12.0}}
    assert judge(straight, demo_rocks, rank, 0.5) == (False, ["marble_rocks"])
    assert judge(dict(straight, distance_on={"cement_sidewalk": 20.0, "marble_rocks": 1.5}), demo_rocks, rank, 0.5)[0]
    assert judge(dict(straight, distance_on={"cement_sidewalk": 20.0, "bush": 0.6}), demo_rocks, rank, 0.5) == \
        (False, ["bush"])
    # When the demonstration's route is on grass (6 (b): grass = sidewalk), grass is never held against a method.
    rank_b = {n: k for k, t in enumerate(b) for n in t}
    demo_b = {"reached": True, "distance_on": {"grass": 18.0, "cement_sidewalk": 2.0}}
    assert judge({"reached": True, "distance_on": {"grass": 20.0}}, demo_b, rank_b, 0.5)[0]
    with pytest.raises(ConfigError, match="no variant 'c'"):
        ranking_of(w, "c")


def test_ranking_ids_do_not_depend_on_the_envs_subset():
    """The ids name the models in the work folder: 6 (b)'s ranking keeps its id when run alone."""
    from sterling.bench.prepare import rankings_of

    cfg = BenchmarkConfig.load()
    full = rankings_of(cfg.envs, cfg.envs)
    assert list(full) == ["r0", "r1"] and "=grass>" in full["r1"]
    only_b = [e for e in cfg.envs if e.name == "6 (b)"]
    assert rankings_of(only_b, cfg.envs) == {"r1": full["r1"]}
    assert rankings_of([cfg.envs[0]], cfg.envs) == {"r0": full["r0"]}


def test_a_subset_run_drives_from_the_full_runs_starts():
    """Trial starts derive from the environment's position in the whole config, not in an --envs
    subset, so the trials of a subset run are the full run's (same starts, same demonstration)."""
    from sterling.bench.run import _job

    cfg = BenchmarkConfig.load()
    cfg.methods, cfg.trials = [], 1
    env_b = [e for e in cfg.envs if e.name == "6 (b)"][0]
    assert env_b.index == 6
    full = _job((6, env_b, 0, 0, cfg, {}, 1))
    subset = _job((0, env_b, 0, 0, cfg, {}, 1))
    assert np.allclose(full[3], subset[3]) and full[4] == subset[4]
    assert full[5]["demonstration"]["distance_on"] == subset[5]["demonstration"]["distance_on"]


def test_calibration_picks_the_centre_of_the_acceptable_range():
    w = [12.5, 25, 50, 100, 200, 400, 800, 1600]
    assert choose_weight(w, [False, False, True, True, True, True, True, False]) == 200  # centre of 50..800
    assert choose_weight(w, [True, False, True, True, True, False, False, False]) == 100  # the longest run
    assert choose_weight(w, [False] * 8) is None


def test_the_old_benchmark_module_names_the_same_objects():
    """`sterling.benchmark` became the subpackage `sterling.bench`; the old module re-exports its names
    (for code written against it, and for workers of a benchmark started before the split)."""
    import sterling.bench.run
    import sterling.benchmark as old

    assert old._job is sterling.bench.run._job and old.BenchmarkConfig is BenchmarkConfig and old.judge is judge
    assert all(getattr(old, name) is not None for name in old.__all__)


def test_trial_starts_are_reproducible_and_differ_between_trials():
    w = World("env1")
    s0, seed0 = trial_start(w, 0, 0, 0)
    s0b, seed0b = trial_start(w, 0, 0, 0)
    s1, seed1 = trial_start(w, 0, 0, 1)
    assert np.array_equal(s0, s0b) and seed0 == seed0b
    assert not np.allclose(s0, s1) and seed0 != seed1
    assert np.hypot(*(s0[:2] - w.evaluation.start[:2])) < 1.5


def test_trial_starts_stay_inside_the_world(tmp_path):
    """A start at the world's corner: noisy draws outside the extent are drawn again."""
    path = tmp_path / "corner.yaml"
    path.write_text("name: corner\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\n"
                    "evaluation: {start: [0, 0, 45], goal: [9, 9], start_noise: [0.5, 0.5, 8], preferences: [grass]}\n")
    w = World(str(path))
    starts = [trial_start(w, 0, 0, k)[0] for k in range(50)]
    assert all(w.inside(s[0], s[1]) for s in starts)
    assert len({tuple(np.round(s, 6)) for s in starts}) == 50


def test_trial_starts_scatter_by_the_worlds_start_noise_in_its_units():
    """env1's start_noise [0.25 m, 0.25 m, 8 deg]: over 400 trials the starts' spread is that (the yaw
    was converted to radians twice, a 0.14 deg spread, until 2026-12-17)."""
    w = World("env1")
    starts = np.array([trial_start(w, 0, 0, k)[0] for k in range(400)])
    d = starts - w.evaluation.start
    assert np.allclose(d[:, :2].std(axis=0), 0.25, rtol=0.15)
    assert np.degrees(d[:, 2].std()) == pytest.approx(8.0, rel=0.15)


def test_benchmark_config_names_file_and_key(tmp_path):
    bad = tmp_path / "b.yaml"
    bad.write_text("envs: [{world: env1}]\nmethods: [geometric, magic]\n")
    with pytest.raises(ConfigError, match=r"b.yaml: methods: unknown method 'magic'"):
        BenchmarkConfig.load(str(bad))
    bad.write_text("envs: []\n")
    with pytest.raises(ConfigError, match="envs"):
        BenchmarkConfig.load(str(bad))
    bad.write_text("envs: [{world: env6, name: '6 (b)', varient: b}]\n")  # drove the default variant silently
    with pytest.raises(ConfigError, match=r"b.yaml: envs\[0\].varient: unknown key"):
        BenchmarkConfig.load(str(bad))
    assert [e.name for e in BenchmarkConfig.load().envs] == ["1", "2", "3", "4", "5", "6 (a)", "6 (b)"]


@pytest.mark.parametrize("methods, problem", [
    ("[geometric, sterling-tiers, sterling]", "sterling-tiers is built from the sterling method's run and exports: list sterling before it"),
    ("[sterling-runtime]", "sterling-runtime is built from the sterling method's run and exports: list sterling before it"),
    ("[sterling, sterling-novelty, sterling-novelty]", "a method is listed twice"),
    ("geometric", "expected a list of method names"),
    ("[{geometric: 1}]", "expected a list of method names"),
])
def test_benchmark_refuses_an_ablation_before_what_it_is_built_from_when_the_methods_are_read(tmp_path, monkeypatch, methods, problem):
    """The benchmark config, its --methods and prepare_models itself refuse a method list whose ablation
    comes before (or without) the sterling method it is built from, before anything is trained: found
    in the preparation, it would stop the run after every seed before it had trained."""
    import sterling.bench.prepare as prepare
    from sterling.bench.hike import HikeConfig

    bad = tmp_path / "b.yaml"
    bad.write_text(f"envs: [{{world: env1}}]\nmethods: {methods}\n")
    with pytest.raises(ConfigError, match=re.escape(f"b.yaml: methods: {problem}")):
        BenchmarkConfig.load(str(bad))
    hike = tmp_path / "h.yaml"  # the hike's config, by the same check
    hike.write_text(f"world: test_trail\nmethods: {methods}\n")
    hike_problem = problem if "sterling-runtime" not in methods else "unknown method 'sterling-runtime'"
    with pytest.raises(ConfigError, match=re.escape(f"h.yaml: methods: {hike_problem}")):
        HikeConfig.load(str(hike))
    if "expected a list" in problem:
        return
    listed = [m.strip() for m in methods.strip("[]").split(",")]
    p = subprocess.run(["/usr/bin/python3", "-m", "sterling", "benchmark", "--work", str(tmp_path / "w"), "--out",
                        str(tmp_path / "out"), "--methods", ",".join(listed), "--train", "none"], capture_output=True, text=True)
    assert p.returncode == 2 and f"--methods: {problem}" in p.stderr and not (tmp_path / "w").exists(), p.stderr
    calls = []
    monkeypatch.setattr(prepare, "_run_step", _fake_steps(calls))
    with pytest.raises(ValueError, match=re.escape(problem)):
        prepare.prepare_models(BenchmarkConfig(seeds=[0, 1], methods=listed), ["train"], [], str(tmp_path / "w"),
                               {"r0": "cement_sidewalk>grass"})
    assert calls == [] and not (tmp_path / "w").exists()


@pytest.mark.parametrize("seeds", ["[1, 1]", "[]", "[true]", "[-1]", "0", "[4294967296]"])
def test_benchmark_and_hike_refuse_the_same_bad_seed_lists(tmp_path, seeds):
    """One rule for `seeds` in both configs (bench.config.seed_list): distinct integers in [0, 2**32 - 1]."""
    from sterling.bench.hike import HikeConfig

    bad = tmp_path / "s.yaml"
    bad.write_text(f"envs: [{{world: env1}}]\nseeds: {seeds}\n")
    with pytest.raises(ConfigError, match=r"s.yaml: seeds: a non-empty list of distinct"):
        BenchmarkConfig.load(str(bad))
    bad.write_text(f"seeds: {seeds}\n")
    with pytest.raises(ConfigError, match=r"s.yaml: seeds: a non-empty list of distinct"):
        HikeConfig.load(str(bad))
    bad.write_text("envs: [{world: env1}]\nseeds: [2, 0]\n")
    assert BenchmarkConfig.load(str(bad)).seeds == [2, 0]


def test_geometric_only_crosses_the_lawn_where_the_demonstration_keeps_to_the_sidewalk(tmp_path):
    """Env. 1: the straight route crosses grass, so geometric-only fails; in Env. 6 (b) grass is as
    good as sidewalk, so it succeeds (the paper's 0/5 and 5/5). The demonstration reaches both goals."""
    run("benchmark", "--work", str(tmp_path), "--methods", "geometric", "--trials", "1", "--envs", "env1,env6:b",
        "--workers", "1")
    res = tmp_path / "results"
    table = read_csv(res / "table.csv")
    assert table == [{"approach": "Geometric-only", "1": "0/1", "6 (b)": "1/1"}]
    md = (res / "table.md").read_text()
    assert "The demonstration (the planner on ground-truth costs)" in md and "cement_sidewalk" in md
    # item 5's condition, per environment: no demonstration left its route's best terrain
    demo_rows = [ln for ln in md.splitlines() if ln.startswith("| 1 | ") or ln.startswith("| 6 (b) | ")]
    assert len(demo_rows) == 2 and all(ln.endswith(" | 0/1 |") for ln in demo_rows), demo_rows
    trials = {(r["env"], r["method"]): r for r in read_csv(res / "trials.csv")}
    demo1, geo1 = trials[("1", "demonstration")], trials[("1", "geometric")]
    assert demo1["reached"] == "1" and float(demo1["off_best_m"]) < 1.0, demo1  # keeps to the sidewalk
    assert geo1["reached"] == "1" and geo1["worse_than_demonstration"] == "grass", geo1
    assert trials[("6 (b)", "demonstration")]["success"] == "1"
    assert float(demo1["length_m"]) > float(geo1["length_m"]) + 0.5  # the sidewalk is the longer way
    for f in ("table.md", "env_1.png", "env_6_b.png", "summary.json"):
        assert (res / f).stat().st_size > 0, f


def test_planner_yaml_keys_mean_the_same_in_the_benchmark_as_on_the_robot():
    """The benchmark reads the robot YAML's planner section through the nodelet's field list: every
    key lands on the same field (and a misspelt or mistyped key is refused, as the nodelet refuses it)."""
    import yaml

    import sterling._core as core
    from sterling.bench.trial import navigator_params
    from sterling.robot import load_robot

    fields = core.NavigatorParams.fields()
    for name in ("spot", "jackal"):
        robot = load_robot(name)
        section = yaml.safe_load(open(robot.path))["planner"]
        got = navigator_params(robot).to_dict()
        assert set(section) <= set(fields), set(section) - set(fields)
        for key, value in section.items():
            assert got[key] == pytest.approx(value), (name, key)
    # Every field, set to a non-default value, reaches the benchmark's navigator (same file as the rostest).
    nondefault = yaml.safe_load(open(os.path.join(os.path.dirname(__file__), "..", "..", "test", "rostest",
                                                  "planner_params_nondefault.yaml")))
    assert set(nondefault) == set(fields)
    got = core.NavigatorParams.from_dict(nondefault).to_dict()
    defaults = core.NavigatorParams().to_dict()
    for key in fields:
        assert got[key] == pytest.approx(nondefault[key]) and got[key] != defaults[key], key
    for bad in ({"max_sped": 0.3}, {"num_arcs": 2.5}, {"num_arcs": 1e10}, {"alpha": float("nan")}, {"use_terrain": 1}):
        with pytest.raises(ValueError):
            core.NavigatorParams.from_dict(bad)
    assert core.NavigatorParams.from_dict({"num_arcs": 31.0}).to_dict()["num_arcs"] == 31  # YAML "31.0", as the nodelet


def test_the_reconfigure_ranges_are_the_cores():
    """dynamic_reconfigure clamps every field to its cfg range whenever any field is set: a range
    narrower than the core's silently changed valid YAML values (max_speed 4 -> 3), a wider one would
    pass values the core refuses. Each cfg bound is valid for the core and just beyond it is not."""
    import sterling._core as core
    from sterling.cfg import PlannerConfig

    for p in PlannerConfig.config_description["parameters"]:
        name, lo, hi = p["name"], p["min"], p["max"]
        for v in (lo, hi):
            assert core.NavigatorParams.from_dict({name: v}).to_dict()[name] == v, (name, v)
        for v in (lo - 1e-3 * max(1.0, abs(lo)), hi + 1e-3 * max(1.0, abs(hi))):
            with pytest.raises(ValueError):
                core.NavigatorParams.from_dict({name: v})


def _without_dense_mode(src, dst):
    """A copy of the exported model `src` whose metadata.json gives no dense_stride_px (an export of a
    model without a dense mode, as the loader sees it)."""
    import json

    import torch

    extra = {"metadata.json": ""}
    m = torch.jit.load(src, _extra_files=extra)
    meta = json.loads(extra["metadata.json"])
    del meta["dense_stride_px"]
    torch.jit.save(m, dst, _extra_files={"metadata.json": json.dumps(meta)})


def test_costmap_stride_from_the_robot_yaml_as_the_nodelet_decides(tmp_path, caplog):
    """`costmap: stride_px` of the robot YAML: dense where the model has a dense mode (0.125 m cells,
    costs from dense()), tiling with a warning where it has none, a bad value refused with the file.
    The costs come from the nodelet's model::Costmapper (sterling._model); a square seen whole holds
    what Python's torch gives for the exported module's dense() there."""
    import torch
    import yaml

    from sterling.bench.trial import CostSource
    from sterling.export import export_model
    from sterling.models import RankHead, VisualEncoder
    from sterling.robot import load_robot

    spot = load_robot("spot")
    cfg = yaml.safe_load(open(spot.path))
    cfg["costmap"]["stride_px"] = 16
    (tmp_path / "dense.yaml").write_text(yaml.safe_dump(cfg))
    robot = load_robot(str(tmp_path / "dense.yaml"))
    torch.manual_seed(0)
    export_model(VisualEncoder().eval(), RankHead().eval(), str(tmp_path / "m.pt"),
                 {"patch_px": 64, "patch_m": 0.5, "method": "test"}, np.zeros((2, 64, 64, 3), np.uint8))
    source = CostSource("sterling", str(tmp_path / "m.pt"))
    tiler = source.bind(robot)
    assert tiler.dense and tiler.stride_px == 16 and (tiler.rows, tiler.cols) == (37, 37)
    bev = np.random.default_rng(0).integers(0, 256, (640, 640, 3), dtype=np.uint8)
    valid = np.full((640, 640), 255, np.uint8)
    valid[:200] = 0
    m = source.costmap(bev, valid, None, (0.0, 0.0, 0.0))
    assert m.cell_m == 0.125 and m.offset_m == 0.1875
    cost = m.cost
    assert (cost[:9] == -1).all() and (cost[13:] >= 0).all()  # squares reaching into the far 200 px: unseen
    assert source.last_frame.evaluated == 37 * 37 and source.last_frame.invalid == 0
    with torch.no_grad():  # a square seen whole is the dense() output there
        d = torch.jit.load(str(tmp_path / "m.pt")).dense(torch.from_numpy(tiler.whole_image(bev, True)))[0].numpy()
    assert cost[20, 7] == pytest.approx(d[20, 7], abs=1e-6)
    assert not source.bind(spot).dense  # the default (0): tiling
    # A model without a dense mode: tiling, and a warning that says why.
    _without_dense_mode(str(tmp_path / "m.pt"), str(tmp_path / "tiled.pt"))
    tiled = CostSource("sterling", str(tmp_path / "tiled.pt"))
    tiler = tiled.bind(robot)
    assert not tiler.dense and tiler.cell_m == 0.5
    assert "no dense mode" in caplog.text
    # A stride that does not divide the model's 64 px patch: tiling and a warning naming both, as the
    # costmap nodelet decides when it loads the model (it threw on every frame before 2026-12-24).
    cfg["costmap"]["stride_px"] = 24
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(cfg))
    caplog.clear()
    tiler = source.bind(load_robot(str(tmp_path / "bad.yaml")))
    assert not tiler.dense and tiler.cell_m == 0.5
    assert "stride_px 24 does not divide the model's patch of 64 px" in caplog.text
    # Ground truth has no model whose patch could differ: the robot file itself is wrong.
    with pytest.raises(ConfigError, match=r"costmap.stride_px: stride_px 24 does not divide .*\(patch.px 64\)"):
        CostSource("fully-supervised", gt_costs={}).bind(load_robot(str(tmp_path / "bad.yaml")))


def test_the_benchmark_costs_frames_with_the_nodelets_costmapper_as_python_torch_runs_the_export(tmp_path):
    """CostSource runs the exported model through the costmap nodelet's model::Costmapper
    (sterling._model, libtorch), not through Python: on a BEV with an unseen band, the costmap is
    the one Python's torch gives for the same TorchScript file on the core tiler's patches (C++/Python
    parity on the same inputs), a model the loader refuses is named, and a source costs nothing
    before it is bound to a robot."""
    import torch

    from sterling.bench.trial import CostSource
    from sterling.export import export_model
    from sterling.models import RankHead, VisualEncoder
    from sterling.robot import load_robot

    torch.manual_seed(3)
    export_model(VisualEncoder().eval(), RankHead().eval(), str(tmp_path / "m.pt"),
                 {"patch_px": 64, "patch_m": 0.5, "method": "test"}, np.zeros((2, 64, 64, 3), np.uint8))
    spot = load_robot("spot")
    source = CostSource("sterling", str(tmp_path / "m.pt"))
    assert type(source.model).__module__ == "sterling._model"
    with pytest.raises(RuntimeError, match="before bind"):
        source.costmap(np.zeros((640, 640, 3), np.uint8), np.zeros((640, 640), np.uint8), None, (0.0, 0.0, 0.0))
    tiler = source.bind(spot)
    rng = np.random.default_rng(5)
    bev = rng.integers(0, 256, (tiler.rows * 64, tiler.cols * 64, 3), dtype=np.uint8)
    valid = np.full(bev.shape[:2], 255, np.uint8)
    valid[:150] = 0
    got = np.asarray(source.costmap(bev, valid, None, (0.0, 0.0, 0.0)).cost)
    chw, cells = tiler.tile(bev, valid, True)
    with torch.no_grad():
        ref = torch.jit.load(str(tmp_path / "m.pt"))(torch.from_numpy(chw)).numpy()
    want = np.asarray(tiler.assemble(cells.tolist(), ref.astype(np.float32).tolist()).cost)
    assert 0 < len(cells) < tiler.rows * tiler.cols and (want >= 0).sum() == len(cells)
    np.testing.assert_allclose(got, want, atol=1e-6)
    assert source.last_frame.evaluated == len(cells) and source.last_frame.novel == 0 == source.novel_cells
    # Bad frames raise ValueError with the Costmapper's message; they never take the interpreter down.
    for bad_bev, bad_valid in ((bev[:-64], valid[:-64]), (bev, valid[:-1]), (bev.astype(np.float32), valid),
                               (bev[..., :1], valid), (np.zeros((0, 0, 3), np.uint8), valid)):
        with pytest.raises(ValueError):
            source.costmap(bad_bev, bad_valid, None, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(np.asarray(source.costmap(bev, valid, None, (0.0, 0.0, 0.0)).cost), want, atol=1e-6)


def test_a_model_of_another_patch_scale_is_refused_as_the_costmap_nodelet_refuses_its_bevs(tmp_path):
    """A model exported at another px/m than the robot's BEV: the costmap nodelet publishes no costmap
    at all with it (core bevMatchesModelResolution), so the benchmark refuses it for that robot file
    instead of measuring a costmap the robot never has."""
    import torch

    from sterling.bench.trial import CostSource
    from sterling.export import export_model
    from sterling.models import RankHead, VisualEncoder
    from sterling.robot import load_robot

    spot = load_robot("spot")
    torch.manual_seed(0)
    export_model(VisualEncoder().eval(), RankHead().eval(), str(tmp_path / "m.pt"),
                 {"patch_px": 64, "patch_m": 0.4, "method": "test"}, np.zeros((2, 64, 64, 3), np.uint8))  # 160 px/m
    with pytest.raises(ConfigError, match=r"bev.resolution: the BEV has 128.000 px/m but the model expects 160.000 px/m"):
        CostSource("sterling", str(tmp_path / "m.pt")).bind(spot)
    import sterling._core as core

    assert core.bev_matches_model_resolution(128.0, 128.0) == ""


def test_novel_cells_of_a_costmap_are_its_seen_novel_cells_through_the_tiler(tmp_path):
    """The whole path of CostSource.costmap (tiled): a model whose novelty bank lies far from any
    BEV patch, so every costed square is novel; only the seen cells of the assembled costmap count,
    and they cost novel_cost. Half the BEV unseen halves the count."""
    import torch

    import sterling._core as core
    from sterling.bench.trial import CostSource
    from sterling.export import export_model
    from sterling.models import RankHead, VisualEncoder
    from sterling.robot import load_robot

    torch.manual_seed(0)
    bank = np.zeros((8, 64), np.float32)
    bank[:, 0] = 1.0  # unit features, all the same: every real patch's distance to them is large
    export_model(VisualEncoder().eval(), RankHead().eval(), str(tmp_path / "m.pt"),
                 {"patch_px": 64, "patch_m": 0.5, "method": "test", "novelty": {"k": 1, "threshold": 1e-6}},
                 np.zeros((2, 64, 64, 3), np.uint8), novelty_bank=bank)
    spot = load_robot("spot")
    source = CostSource("sterling", str(tmp_path / "m.pt"), novelty=core.NoveltyParams(True, 0.7))
    tiler = source.bind(spot)
    bev = np.random.default_rng(0).integers(0, 256, (tiler.rows * 64, tiler.cols * 64, 3), dtype=np.uint8)
    valid = np.full(bev.shape[:2], 255, np.uint8)
    m = source.costmap(bev, valid, None, (0.0, 0.0, 0.0))
    cost = np.asarray(m.cost)
    assert (cost >= 0).all() and np.allclose(cost, 0.7) and source.novel_cells == cost.size
    assert np.asarray(m.novel).all()
    valid[: bev.shape[0] // 2] = 0  # the far half unseen
    m = source.costmap(bev, valid, None, (0.0, 0.0, 0.0))
    seen = int((np.asarray(m.cost) >= 0).sum())
    assert 0 < seen < cost.size and source.novel_cells == cost.size + seen
    # Dense (stride 16 px): every square is costed, seen or not; only the seen cells count (the count
    # took every flagged square before 2026-12-24).
    import yaml

    cfg = yaml.safe_load(open(spot.path))
    cfg["costmap"]["stride_px"] = 16
    (tmp_path / "dense.yaml").write_text(yaml.safe_dump(cfg))
    dense_source = CostSource("sterling", str(tmp_path / "m.pt"), novelty=core.NoveltyParams(True, 0.7))
    dense = dense_source.bind(load_robot(str(tmp_path / "dense.yaml")))
    assert dense.dense
    bev = np.random.default_rng(1).integers(0, 256, (640, 640, 3), dtype=np.uint8)
    valid = np.full((640, 640), 255, np.uint8)
    valid[:320] = 0
    m = dense_source.costmap(bev, valid, None, (0.0, 0.0, 0.0))
    seen = int((np.asarray(m.cost) >= 0).sum())
    assert 0 < seen < dense.rows * dense.cols and dense_source.novel_cells == seen == int(np.asarray(m.novel).sum())
    assert dense_source.last_frame.evaluated == dense.rows * dense.cols > seen  # every square costed and flagged


def _fake_steps(calls, fail_with=None):
    """A stand-in for prepare._run_step (the `python3 -m sterling <step>` processes of the benchmark's preparation): it
    writes the file each step promises (an empty placeholder) and exits 0, except fit-utility of
    STERLING (no --min-tier-gap) for the ranking r0, which refuses (exit 3) and writes nothing;
    `fail_with` (exit code of cluster) breaks that step outright."""
    from sterling.utility import TierSeparationError

    def run(argv):
        step, args = argv[0], argv[1:]
        calls.append(step)
        out = args[args.index("--out") + 1]
        if step == "cluster" and fail_with:
            return fail_with
        if step == "fit-utility" and "--min-tier-gap" not in args and out.endswith("_r0.pt"):
            return TierSeparationError.EXIT_CODE
        target = {"train": os.path.join(out, "model.pt"), "cluster": os.path.join(out, "clusters.yaml")}.get(step, out)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        open(target, "w").close()
        return 0

    return run


def test_a_refused_utility_is_a_model_missing_from_the_table_not_a_stopped_benchmark(tmp_path, monkeypatch):
    """fit-utility refusing STERLING's utility for one ranking (its tier check, exit 3) leaves that
    model out: the other ranking, SE-R-like and the other seeds are still prepared, the methods built
    on that utility (novelty, runtime re-ranking) have no model either, and the trials run with the
    missing model as failures that the report names. Any other failing step still stops the run."""
    import json

    import sterling.bench.prepare as prepare
    from sterling.bench.run import run_benchmark

    calls = []
    monkeypatch.setattr(prepare, "_run_step", _fake_steps(calls))
    cfg = BenchmarkConfig(seeds=[0, 1], methods=["geometric", "sterling", "ser", "sterling-novelty", "sterling-runtime"])
    rankings = {"r0": "cement_sidewalk>grass", "r1": "grass>cement_sidewalk"}
    models = prepare.prepare_models(cfg, ["train"], [], str(tmp_path / "work"), rankings)
    for seed in (0, 1):
        refused = models[("sterling", rankings["r0"], seed)]
        assert isinstance(refused, prepare.NoModel) and refused.seed == seed, refused
        assert "fit-utility refused" in refused.reason and "separate adjacent operator tiers" in refused.reason
        assert models[("sterling", rankings["r1"], seed)].endswith(f"seed{seed}/models/sterling_r1.pt")
        assert models[("ser", rankings["r0"], seed)].endswith(f"seed{seed}/models/ser_r0.pt")
        assert isinstance(models[("sterling-novelty", rankings["r0"], seed)], prepare.NoModel)
        assert models[("sterling-novelty", rankings["r1"], seed)] == models[("sterling", rankings["r1"], seed)]
        assert all(isinstance(models[("sterling-runtime", r, seed)], prepare.NoModel) for r in rankings.values())
    assert calls.count("export") == 2 * 3  # sterling r1, ser r0 and r1, per seed: none for the refused utility

    monkeypatch.setattr(prepare, "_run_step", _fake_steps([], fail_with=1))
    with pytest.raises(RuntimeError, match=r"`python3 -m sterling cluster .*` failed \(exit 1\)"):
        prepare.prepare_models(cfg, ["train"], [], str(tmp_path / "broken"), rankings)

    # The run: Env. 1 (its ranking is r0 of the full config) with geometric-only and the refused model.
    cfg = BenchmarkConfig.load()
    cfg.envs, cfg.methods, cfg.trials, cfg.seeds = cfg.envs[:1], ["geometric", "sterling"], 1, [1]
    order = terrain_order(ranking_of(World(cfg.envs[0].world), cfg.envs[0].variant))
    missing = prepare.NoModel("sterling", 1, order, "fit-utility refused: the held-out costs do not separate ...")
    run_benchmark(cfg, {("sterling", order, 1): missing}, str(tmp_path / "results"), workers=1)
    trials = {r["method"]: r for r in read_csv(tmp_path / "results" / "trials.csv")}
    assert trials["sterling"]["status"] == "no_model" and trials["sterling"]["success"] == "0"
    assert float(trials["sterling"]["length_m"]) == 0.0 and trials["geometric"]["status"] != "no_model"
    assert read_csv(tmp_path / "results" / "table.csv")[1] == {"approach": "STERLING (ours)", "1": "0/1"}
    md = (tmp_path / "results" / "table.md").read_text()
    assert f"- STERLING (ours), seed 1, ranking `{order}`: fit-utility refused" in md
    summary = json.loads((tmp_path / "results" / "summary.json").read_text())
    assert summary["no_model"] == [{"method": "sterling", "seed": 1, "ranking": order, "reason": missing.reason}]


def test_a_demonstration_off_its_routes_best_terrain_is_an_environment_fault():
    from sterling.bench.trial import demonstration_fault
    rank = {"cement_sidewalk": 0, "grass": 1, "marble_rocks": 2}
    kept = {"reached": True, "status": "goal", "distance_on": {"cement_sidewalk": 20.0, "grass": 0.4, "marble_rocks": 0.1}}
    assert demonstration_fault(kept, rank, 0.5) == (pytest.approx(0.5), None)  # 0.5 m below the best: allowed
    strays = dict(kept, distance_on={"cement_sidewalk": 12.0, "grass": 10.5, "marble_rocks": 3.2})
    off, fault = demonstration_fault(strays, rank, 0.5)
    assert off == pytest.approx(13.7) and "grass 10.5 m" in fault and "marble_rocks 3.2 m" in fault
    lost = dict(kept, reached=False, status="time_limit")
    assert "goal not reached (time_limit)" in demonstration_fault(lost, rank, 0.5)[1]
    # A route on grass alone has grass as its best terrain: nothing below it was driven.
    assert demonstration_fault(dict(kept, distance_on={"grass": 20.0}), rank, 0.5)[1] is None


def test_the_tables_demonstration_count_is_check_worlds_rule_on_unrounded_metres():
    """table.md's "off it by more than 0.5 m" column and check-worlds judge a demonstration by one
    function on the raw metres: 0.504 m off is a stray (it rounds to 0.50 in trials.csv)."""
    from sterling.bench.config import BenchmarkConfig, EnvSpec
    from sterling.bench.report import _demonstration_md
    from sterling.bench.trial import demonstration_fault
    cfg = BenchmarkConfig(trials=2, seeds=[0], methods=[], envs=[EnvSpec("1", "env1", "default")])
    on = [{"cement_sidewalk": 20.0, "grass": 0.504}, {"cement_sidewalk": 20.0, "grass": 0.496}]
    results = {(0, k, 0): (None, None, None, None, None,
                           {"demonstration": {"reached": True, "status": "goal", "distance_on": d}})
               for k, d in enumerate(on)}
    md = _demonstration_md(cfg, results)
    assert md[-1].startswith("| 1 | cement_sidewalk 20.0, grass 0.5 | 0.50 |") and md[-1].endswith(" | 1/2 |"), md
    rank = {"cement_sidewalk": 0, "grass": 1}
    assert [demonstration_fault(results[(0, k, 0)][5]["demonstration"], rank, 0.5)[1] is not None
            for k in range(2)] == [True, False]


def test_check_worlds_passes_a_kept_route_and_fails_a_forced_crossing(tmp_path):
    """check-worlds (issue 10 item 5) drives the demonstration alone: Env. 1's sidewalk way round the
    lawn keeps to the preferred terrain; calib_c's brick path has a grass gap that must be crossed,
    so its demonstration drives grass and the check exits 1 naming it."""
    cfg = tmp_path / "bench.yaml"
    cfg.write_text("envs:\n- {name: \"1\", world: env1}\n- {name: gap, world: calib_c}\ntrials: 1\n")
    p = subprocess.run([PY, "-m", "sterling", "check-worlds", "--config", str(cfg), "--seeds", "100", "--workers", "1",
                        "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert p.returncode == 1, p.stderr[-3000:]
    assert "leaves the preferred terrain in Env. gap" in p.stderr and "Env. 1," not in p.stderr
    import json
    rep = json.loads((tmp_path / "out" / "worldcheck.json").read_text())
    assert rep["faults"]["1"] == [] and len(rep["faults"]["gap"]) == 1 and "grass" in rep["faults"]["gap"][0]
    assert "| 1 | env1:default | 1 | 1 | 1 |" in (tmp_path / "out" / "worldcheck.md").read_text()


def test_trajectory_picture_names_the_world_and_the_method_it_shows(monkeypatch, tmp_path):
    """A benchmark column names its world ("Env. 6 (b) (env6)"); `drive` names the world and variant,
    and the method it drove (a geometric drive is not labelled STERLING)."""
    import sterling.bench.plots as plots
    from sterling.bench.config import EnvSpec
    from sterling.drive import check_model
    from sterling.sim.world import World

    shown = {}

    def capture(fig, path, dpi):
        ax = fig.axes[0]
        shown[os.path.basename(path)] = (ax.get_title(), [t.get_text() for t in ax.get_legend().get_texts()])

    monkeypatch.setattr(plots, "save_figure", capture)
    world = World("env6")
    xy = np.array([world.evaluation.start[:2], world.evaluation.goal])
    tiers = [["cement_sidewalk", "grass"], ["bush"]]
    plots.plot_env(world, EnvSpec("6 (b)", "env6", "b"), tiers, {"sterling": [xy]}, str(tmp_path / "bench.png"))
    plots.plot_env(world, EnvSpec("env6", "env6", "b"), tiers, {check_model(None, False): [xy]}, str(tmp_path / "drive.png"))
    assert shown["bench.png"][0].startswith("Env. 6 (b) (env6): ") and shown["bench.png"][1] == ["STERLING (ours)"]
    assert shown["drive.png"][0].startswith("env6 (b): ") and shown["drive.png"][1] == ["Geometric-only"]
