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


def test_operator_goal_lookahead_and_reset(world, op):
    t = world.trail
    pose = lateral(t, 20.0, 0.8)
    assert op.progress(pose) == pytest.approx(20.0, abs=0.3)
    g = np.array(op.goal(pose))
    assert np.linalg.norm(g - t.point_at(26.0)[0]) < 0.3
    assert np.linalg.norm(np.array(op.goal(lateral(t, t.length - 1.0, 0.0))) - t.centreline[-1]) < 0.3  # clipped at the end
    back = op.reset_pose(pose)
    assert np.linalg.norm(back[:2] - t.point_at(20.0)[0]) < 0.3 and abs(back[2] - t.point_at(20.0)[1]) < 1e-6
    assert op.check(back) is None


def test_geometric_hike_follows_the_moving_goal_and_the_operator_puts_it_back(world):
    """With the paper's 6 m lookahead the geometric planner stays on this gently winding trail; with a
    goal 25 m ahead it cuts the bends, and every intervention puts it back on the trail."""
    src = CostSource("geometric")
    near = run_hike(world, SPOT, src, sim_seed=1, params=HikeParams(), length=40.0)
    assert near["finished"] and near["covered_m"] > 38.0
    assert len(near["interventions"]) <= 1
    far = run_hike(world, SPOT, src, sim_seed=1, params=HikeParams(lookahead=25.0), length=40.0)
    reasons = [i[2] for i in far["interventions"]]
    assert reasons and set(reasons) <= {"off_trail", "hazard", "wrong_fork", "stuck"}, reasons
    assert per_km(far) > per_km(near)
    # After each intervention (a NaN break in the track) the robot stands on the trail.
    traj = far["trajectory"]
    op = TrailOperator(world, world.trail, SPOT.footprint)
    for k in np.nonzero(np.isnan(traj[:, 0]))[0]:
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
