"""The long trail (issue 14, item 2): its layout, the simulated operator's interventions on scripted
poses (off the trail, on the hazard, on a fork), and the hike driven by the navigator."""
import math

import numpy as np
import pytest

from sterling.bench.hike import HikeParams, per_km, run_hike
from sterling.bench.trial import CostSource
from sterling.config import ConfigError
from sterling.robot import load_robot
from sterling.sim.trail import TrailOperator
from sterling.sim.world import World

SPOT = load_robot("spot")


@pytest.fixture(scope="module")
def world():
    return World("test_trail")


@pytest.fixture()
def op(world):
    return TrailOperator(world, world.trail, SPOT.footprint)


def lateral(layout, s, offset):
    """The pose `offset` m left of the centreline at `s` m, heading along the trail."""
    p, h = layout.point_at(s)
    return np.array([p[0] - offset * math.sin(h), p[1] + offset * math.cos(h), h])


def test_layout_paints_trail_edges_hazard_and_fork(world):
    t = world.trail
    lib = world.library
    assert 60.0 < t.length < 70.0 and len(t.forks) == 1
    surfaces = {lib.names[world.label_at(*lateral(t, s, 0.0)[:2])] for s in np.arange(1, t.length - 1, 2.0)}
    assert surfaces == {"dirt", "cement_sidewalk"}
    left_hazard = [lib.names[world.label_at(*lateral(t, s, 1.1 + 1.5 + 1.0)[:2])] for s in np.arange(1, t.length - 1, 2.0)]
    assert set(left_hazard) == {"bush"}
    fork_mid = t.forks[0][len(t.forks[0]) * 3 // 4]
    assert lib.names[world.label_at(*fork_mid)] in ("dirt", "cement_sidewalk")


def test_operator_interventions_on_scripted_poses(world, op):
    t = world.trail
    junction = t.fork_at[0]
    quiet = [s for s in np.arange(2.0, t.length - 2.0, 1.0) if abs(s - junction) > 8.0]
    # On the centreline, and with the body's edge 0.4 m off the trail: no intervention.
    half_w = SPOT.footprint[1] / 2
    for s in quiet:
        assert op.check(lateral(t, s, 0.0)) is None, s
        assert op.check(lateral(t, s, -(1.1 + 0.4 - half_w))) is None, s
    # The body's edge more than 0.5 m off the trail (to the right, away from the hazard).
    for s in quiet:
        assert op.check(lateral(t, s, -(1.1 + 0.7 + half_w))) == "off_trail", s
    # On the hazard strip (left), even one corner.
    for s in quiet:
        assert op.check(lateral(t, s, 1.1 + 1.5 + half_w - 0.05)) == "hazard", s
    # Down the fork, past a trail width from the main trail: the wrong branch.
    branch = t.forks[0]
    a = math.atan2(*(branch[-1] - branch[0])[::-1])
    deep = branch[int(len(branch) * 0.6)]
    assert op.check(np.array([deep[0], deep[1], a])) == "wrong_fork"
    near = branch[int(1.0 / t.step)]  # 1 m from the junction: still at the trail
    assert op.check(np.array([near[0], near[1], a])) is None


def test_operator_goal_lookahead_and_reset(world):
    t = world.trail
    pose = lateral(t, 20.0, 0.8)
    pose[2] += 0.3  # looking off the trail's direction
    ahead = TrailOperator(world, t, SPOT.footprint)  # the paper: six metres in front of the robot
    g = np.array(ahead.goal(pose))
    assert np.allclose(g, pose[:2] + 6.0 * np.array([math.cos(pose[2]), math.sin(pose[2])]))
    on_trail = TrailOperator(world, t, SPOT.footprint, goal_mode="trail")
    assert on_trail.progress(pose) == pytest.approx(20.0, abs=0.3)
    assert np.linalg.norm(np.array(on_trail.goal(pose)) - t.point_at(26.0)[0]) < 0.3
    end = lateral(t, t.length - 1.0, 0.0)
    assert np.linalg.norm(np.array(on_trail.goal(end)) - t.centreline[-1]) < 0.3  # clipped at the end
    back = ahead.reset_pose(pose)
    assert np.linalg.norm(back[:2] - t.point_at(20.0)[0]) < 0.3 and abs(back[2] - t.point_at(20.0)[1]) < 1e-6
    assert ahead.check(back) is None
    with pytest.raises(ValueError, match="goal_mode"):
        TrailOperator(world, t, SPOT.footprint, goal_mode="map")


def test_geometric_hike_needs_the_operator_and_is_put_back_on_the_trail(world):
    """Goal on the trail ahead: the geometric planner follows this gently winding trail. Goal in front
    of the robot (the paper's hike, no map): without terrain costs nothing keeps it on the trail, the
    operator intervenes, and each intervention puts it back on the trail."""
    src = CostSource("geometric")
    guided = run_hike(world, SPOT, src, sim_seed=1, params=HikeParams(goal_mode="trail"), length=40.0)
    assert guided["finished"] and guided["covered_m"] > 38.0
    assert len(guided["interventions"]) <= 1
    blind = run_hike(world, SPOT, src, sim_seed=1, params=HikeParams(), length=40.0)
    reasons = [i[2] for i in blind["interventions"]]
    assert len(reasons) >= 2 and set(reasons) <= {"off_trail", "hazard", "wrong_fork", "stuck"}, reasons
    assert per_km(blind) > per_km(guided)
    traj = blind["trajectory"]
    op = TrailOperator(world, world.trail, SPOT.footprint)
    breaks = np.nonzero(np.isnan(traj[:, 0]))[0]
    assert len(breaks) == len(reasons)
    for k in breaks:  # after a break in the track the robot stands on the trail
        assert op._trail_distance(traj[k + 1][None, :])[0] < 0.05


def test_trail_section_errors_name_the_key(tmp_path):
    path = tmp_path / "bad_trail.yaml"
    path.write_text("name: x\nextent: [0, 0, 80, 30]\ndefault_terrain: grass\n"
                    "trail: {origin: [10, 15], rows: 1, row_length: 60, hazard: lava}\n")
    with pytest.raises(ConfigError, match=r"bad_trail.yaml.*trail.hazard.*lava"):
        World(str(path))
    path.write_text("name: x\nextent: [0, 0, 50, 30]\ndefault_terrain: grass\n"
                    "trail: {origin: [10, 15], rows: 1, row_length: 60}\n")
    with pytest.raises(ConfigError, match=r"trail.*outside the world's extent"):
        World(str(path))
    path.write_text("name: x\nextent: [0, 0, 80, 30]\ndefault_terrain: grass\n"
                    "trail: {origin: [10, 15], rows: 1, row_length: 60, row_spacing: 20, forks: 1, fork_length: 30}\n")
    with pytest.raises(ConfigError, match=r"trail.fork_length.*next row"):
        World(str(path))


def test_forks_stay_on_the_trail_whatever_the_draw(tmp_path):
    for seed in range(8):  # many forks on a short trail: the random junctions are clipped to the trail
        path = tmp_path / f"forks{seed}.yaml"
        path.write_text(f"name: x\nextent: [0, 0, 80, 40]\ndefault_terrain: grass\ntexture_resolution: 10\n"
                        f"trail: {{origin: [10, 20], rows: 1, row_length: 60, row_spacing: 30, forks: 10, seed: {seed}}}\n")
        t = World(str(path)).trail
        assert all(0.0 < s < t.length for s in t.fork_at), (seed, t.fork_at)


def test_hike_command_writes_its_report_and_names_bad_config_keys(tmp_path):
    import subprocess

    cfg = tmp_path / "hike.yaml"
    cfg.write_text("world: test_trail\nmethods: [geometric]\noperator: {lookahead: 6.0}\n")
    out = tmp_path / "out"
    p = subprocess.run(["/usr/bin/python3", "-m", "sterling", "hike", "--config", str(cfg), "--work", str(tmp_path / "w"),
                        "--out", str(out), "--length", "20", "--sim-seed", "3"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert {"hike.md", "hike.csv", "trajectory.png"} <= {f.name for f in out.iterdir()}
    rows = (out / "hike.csv").read_text().splitlines()
    assert len(rows) == 2 and rows[0].startswith("method,seed,covered_m")
    import csv

    assert next(csv.DictReader(rows))["sim_seed"] == "3"  # --sim-seed overrides the config's sim_seed
    assert "Geometric-only" in (out / "hike.md").read_text()
    cfg.write_text("world: test_trail\nmethods: [geometric]\noperator: {lookahed: 6.0}\n")
    p = subprocess.run(["/usr/bin/python3", "-m", "sterling", "hike", "--config", str(cfg), "--work", str(tmp_path / "w"),
                        "--out", str(tmp_path / "out2")], capture_output=True, text=True)
    assert p.returncode != 0 and "operator.lookahed" in p.stderr and "hike.yaml" in p.stderr
    assert not (tmp_path / "out2").exists()
    cfg.write_text("world: test_trail\nmethods: [geometric]\n")
    p = subprocess.run(["/usr/bin/python3", "-m", "sterling", "hike", "--config", str(cfg), "--work", str(tmp_path / "w"),
                        "--out", str(tmp_path / "out3"), "--methods", "geometric,sterling-runtime"], capture_output=True, text=True)
    assert p.returncode != 0 and "sterling-runtime" in p.stderr and not (tmp_path / "out3").exists()
    # sterling-novelty drives sterling's exports: refused before any preparation unless sterling comes first.
    for methods in ("sterling-novelty", "sterling-novelty,sterling"):
        p = subprocess.run(["/usr/bin/python3", "-m", "sterling", "hike", "--config", str(cfg), "--work", str(tmp_path / "w"),
                            "--out", str(tmp_path / "out4"), "--methods", methods], capture_output=True, text=True)
        assert p.returncode == 2 and "list sterling before it" in p.stderr and not (tmp_path / "out4").exists(), p.stderr


def test_hike_leaves_out_a_method_whose_model_was_refused_and_names_it(tmp_path, monkeypatch):
    """A method whose preparation refused its model (prepare.NoModel, e.g. fit-utility's tier check) is
    not hiked; the others are, and hike.md names the missing one with the reason. With nothing left to
    hike the command fails and writes no report."""
    import sterling.bench.prepare as prepare
    from sterling.cli import main

    def refused(cfg, train, val, work, rankings, reuse=None, **kw):
        return {(m, order, s): prepare.NoModel(m, s, order, "fit-utility refused: tiers not separated")
                for m in cfg.methods if m != "geometric" for order in rankings.values() for s in cfg.seeds}

    monkeypatch.setattr(prepare, "prepare_models", refused)
    cfg = tmp_path / "hike.yaml"
    cfg.write_text("world: test_trail\nmethods: [geometric, sterling, sterling-novelty]\n")
    out = tmp_path / "out"
    args = ["hike", "--config", str(cfg), "--train", str(tmp_path / "none"), "--work", str(tmp_path / "w"),
            "--length", "10"]
    assert main([*args, "--out", str(out)]) == 0
    rows = (out / "hike.csv").read_text().splitlines()
    assert len(rows) == 2 and rows[1].startswith("geometric,0,")
    md = (out / "hike.md").read_text()
    assert "Not hiked (no model):\n- STERLING (ours) seed 0: fit-utility refused: tiers not separated" in md
    assert "- STERLING with novelty scoring (~costmap/novelty) seed 0: fit-utility refused" in md
    assert main([*args, "--methods", "sterling", "--out", str(tmp_path / "out2")]) == 1
    assert not (tmp_path / "out2").exists()
