"""The launch files' parameters as roslaunch resolves them (`roslaunch --dump-params`: no master,
no nodes): a launch argument overrides a robot YAML key only when it is given."""
import os
import shutil
import subprocess

import pytest
import yaml

pytestmark = pytest.mark.skipif(shutil.which("roslaunch") is None, reason="roslaunch not installed")

HERE = os.path.dirname(os.path.abspath(__file__))
SPOT = os.path.join(HERE, "..", "..", "config", "spot.yaml")


def dump_params(launch, *args):
    p = subprocess.run(["roslaunch", "--dump-params", "sterling", launch, *args], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    return yaml.safe_load(p.stdout)


@pytest.fixture
def geometric_yaml(tmp_path):
    """spot.yaml with planner/use_terrain false."""
    cfg = yaml.safe_load(open(SPOT))
    cfg["planner"]["use_terrain"] = False
    path = tmp_path / "geometric.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


@pytest.mark.parametrize("launch, key", [("sterling.launch", "/planner/planner/use_terrain"),
                                         ("planner.launch", "/planner/planner/use_terrain"),
                                         ("sim.launch", "/planner/planner/use_terrain")])
def test_use_terrain_comes_from_the_robot_yaml_unless_the_launch_argument_is_given(geometric_yaml, launch, key):
    # The launch files wrote use_terrain:=true (their default) over the YAML's false before 2026-12-24.
    assert dump_params(launch, f"config:={geometric_yaml}")[key] is False
    assert dump_params(launch, f"config:={geometric_yaml}", "use_terrain:=true")[key] is True
    assert dump_params(launch, f"config:={SPOT}")[key] is True
    assert dump_params(launch, f"config:={SPOT}", "use_terrain:=false")[key] is False
