"""End to end on the demo's training data (scripts/demo.sh): simulate, extract, train STERLING,
cluster, rank, fit the cost head, export, and drive Env. 1 in lockstep (the benchmark) and through
the nodelets.

Its own file, the suite's longest (12.6 min alone on two cores, 21 min in a CI run beside the other files before its validation bags were shortened, 2026-12-18): `pytest -n 2 --dist loadfile`
(scripts/test.sh) runs it beside the other files instead of after the benchmark's."""
import os

import pytest

from test_benchmark import read_csv, run


@pytest.fixture(scope="module")
def tiny_campus(tmp_path_factory):
    """The demo's training data (scripts/demo.sh): the nine campus terrains, one train trajectory of
    75 s each, the same bags as the demo's (a bag's seed is its terrain and index, not its length);
    and the first 30 s of the demo's validation trajectories. Nothing the drives use depends on the
    validation data (train only logs its loss; the cost head is fitted on train and checked on it),
    and 30 s per terrain still gives fit-utility's check 674 held-out samples, 57-313 per tier
    (measured 2026-12-18); the shorter bags save a third of the fixture's simulation and extraction. (A 45 s two-terrain
    training set used before was too little data: its model gave a third of held-out sidewalk
    patches a grass-like cost and drove 9 m of grass.)"""
    root = tmp_path_factory.mktemp("e2e")
    common = ("--recipe", "paper", "--world", "campus", "--trajectories", "2", "--seed", "1", "--out", str(root / "bags"))
    run("simulate", *common, "--split", "train", "--scale", "0.25")
    run("simulate", *common, "--split", "val", "--scale", "0.1")
    run("extract", str(root / "bags" / "train"), "--out", str(root / "train"))
    run("extract", str(root / "bags" / "val"), "--out", str(root / "val"))
    return root


def test_end_to_end_sterling_reaches_the_goal_and_avoids_the_lawn(tiny_campus):
    """Issue 6, item 4: train STERLING on the demo's data (20 epochs, as the demo), cluster, rank
    (simulated operator), fit the utility, export, and drive one trial of Env. 1 with the result: the
    goal is reached and no terrain less preferred than the demonstration's (grass) is traversed."""
    work = tiny_campus / "work"
    run("benchmark", "--train", str(tiny_campus / "train"), "--val", str(tiny_campus / "val"), "--work", str(work),
        "--methods", "sterling", "--envs", "env1", "--trials", "1", "--epochs", "20", "--workers", "1")
    assert os.path.isfile(work / "seed0" / "models" / "sterling_r0.pt")
    trials = {r["method"]: r for r in read_csv(work / "results" / "trials.csv")}
    s = trials["sterling"]
    assert s["reached"] == "1", s
    assert s["worse_than_demonstration"] == "" and s["success"] == "1", \
        f"lockstep: {s['distance_on']} (demonstration {trials['demonstration']['distance_on']})"
    assert read_csv(work / "results" / "table.csv") == [{"approach": "STERLING (ours)", "1": "1/1"}]


def test_end_to_end_the_nodelet_pipeline_drives_the_same_model_through_ros(tiny_campus, tmp_path):
    """The same exported model in the full nodelet pipeline (roslaunch sim.launch, simulator on
    /clock, terrain mode, goal in the world frame): the model loads, costmaps flow, and the planner
    drives the robot to Env. 1's goal along the sidewalk, not across the lawn (the metres per terrain
    are measured on the true trajectory after the goal was sent)."""
    model = tiny_campus / "work" / "seed0" / "models" / "sterling_r0.pt"
    if not model.exists():
        pytest.skip("needs the model of test_end_to_end_sterling_reaches_the_goal_and_avoids_the_lawn")
    # Real time: at 1.5x on two cores the simulator and the nodelets fall behind.
    p = run("drive", "--world", "env1", "--model", str(model), "--out", str(tmp_path), "--speed", "1.0")
    import json

    res = json.loads((tmp_path / "summary.json").read_text())
    assert res["reached"], (res, p.stdout)
    assert res["min_goal_distance_m"] <= 0.6 and res["length_m"] > 19.0, res
    assert (tmp_path / "trajectory.png").stat().st_size > 0
    assert (tmp_path / "costmap.png").stat().st_size > 0  # the costmap nodelet published cost images
    assert "goal REACHED" in p.stdout
    # Preference-following through the nodelets: the straight route has 14 m of grass, the lockstep
    # demonstration drives none of it.
    assert res["traversed_m"].get("grass", 0.0) <= 1.0 and res["fraction_on_preferred"] >= 0.95, \
        f"through the nodelets: {res['traversed_m']}"
