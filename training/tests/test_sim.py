"""Simulator: determinism, geometry, configured feel, look-alikes, bag contents, bad world files."""
import hashlib
import math
import os
import subprocess
import textwrap

import cv2
import numpy as np
import pytest
import yaml

import sterling._core as core
from sterling.config import CONFIG_DIR, ConfigError
from sterling.robot import load_robot
from sterling.sim.simulator import Simulator, TeleopPolicy
from sterling.sim.world import World

SPOT = load_robot("spot")


def write_world(tmp_path, body, name="w"):
    path = tmp_path / f"{name}.yaml"
    path.write_text(textwrap.dedent(body))
    return str(path)


def simulate(tmp_path, seed, name, minutes=0.05, robot="spot"):
    out = str(tmp_path / name)
    subprocess.run(["/usr/bin/python3", "-m", "sterling", "simulate", "--world", "test_small", "--robot", robot,
                    "--minutes", str(minutes), "--seed", str(seed), "--out", out],
                   check=True, capture_output=True, text=True)
    return out


def sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def test_same_seed_gives_byte_identical_bags(tmp_path):
    a = simulate(tmp_path, 5, "a.bag")
    b = simulate(tmp_path, 5, "b.bag")
    c = simulate(tmp_path, 6, "c.bag")
    assert sha(a) == sha(b)
    assert sha(a) != sha(c)
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".part")]  # no temporary left behind


def test_recipe_bags_are_the_same_for_any_number_of_worker_processes(tmp_path):
    """`simulate --recipe --workers N` simulates one bag per process; each bag's seed fixes its
    bytes, so two processes write what one writes."""
    def recipe(workers):
        out = tmp_path / f"w{workers}"
        p = subprocess.run(["/usr/bin/python3", "-m", "sterling", "simulate", "--recipe", "paper", "--world",
                            "test_terrains", "--terrains", "grass,bush", "--trajectories", "2", "--minutes", "0.05",
                            "--seed", "4", "--workers", str(workers), "--out", str(out)],
                           check=True, capture_output=True, text=True)
        return {str(f.relative_to(out)): sha(f) for f in sorted(out.rglob("*.bag"))}, p.stderr

    one, _ = recipe(1)
    two, log = recipe(2)
    assert sorted(one) == ["train/bush_0.bag", "train/grass_0.bag", "val/bush_1.bag", "val/grass_1.bag"]
    assert one == two
    assert "(2 processes)" in log, log
    assert not list(tmp_path.rglob(".*.part"))


def test_the_bag_file_writes_what_a_plain_file_does(tmp_path):
    """`rosio.BagFile` (rosbag's seek to the end before each message made free) writes the same bytes
    as Python's own file, across chunks whose headers rosbag rewrites in place, and reads back."""
    import rosbag
    from std_msgs.msg import String

    from sterling.sim.rosio import BagFile, stamp

    def write(target):
        with rosbag.Bag(target, "w", chunk_threshold=300) as bag:  # a new chunk every few messages
            for i in range(200):
                bag.write("/a" if i % 3 else "/b", String(data="x" * (i % 17)), stamp(1000.0 + 0.01 * i))

    write(str(tmp_path / "plain.bag"))
    write(BagFile(str(tmp_path / "ours.bag"), block=64))  # blocks smaller than a chunk: flushed in between
    assert (tmp_path / "ours.bag").read_bytes() == (tmp_path / "plain.bag").read_bytes()
    with rosbag.Bag(str(tmp_path / "ours.bag")) as bag:
        assert bag.get_message_count() == 200
        assert [m.data for _, m, _ in bag.read_messages(topics=["/b"])][:3] == ["", "x" * 3, "x" * 6]


def test_bag_topics_rates_frames_and_stamps_in_python_and_cpp(tmp_path):
    import rosbag

    path = simulate(tmp_path, 1, "spot.bag", minutes=0.2)
    expected = {  # topic: (type, rate Hz, frame_id)
        "/imu/data": ("sensor_msgs/Imu", 200.0, "base_link"),
        "/joint_states": ("sensor_msgs/JointState", 25.0, ""),
        "/foot_states": ("sterling/FootStates", 25.0, "base_link"),
        "/odom": ("nav_msgs/Odometry", 50.0, "odom"),
        "/tf": ("tf2_msgs/TFMessage", 50.0, None),
        "/camera/image_raw/compressed": ("sensor_msgs/CompressedImage", 10.0, "camera_optical"),
        "/camera/camera_info": ("sensor_msgs/CameraInfo", 10.0, "camera_optical"),
        "/sim/terrain": ("sterling/TerrainLabel", 25.0, "base_link"),
        "/sim/pose": ("geometry_msgs/PoseStamped", 50.0, "world"),
    }
    duration = 0.2 * 60.0
    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info().topics
        for topic, (typ, rate, frame) in expected.items():
            assert info[topic].msg_type == typ
            assert abs(info[topic].message_count - rate * duration) <= 1, topic
        assert info["/tf_static"].message_count == 1 and info["/sim/terrain_map"].message_count == 1
        last = {}
        for topic, msg, t in bag.read_messages():
            h = msg.transforms[0].header if topic.startswith("/tf") else msg.header
            if topic in expected and expected[topic][2] is not None:
                assert h.frame_id == expected[topic][2], topic
            assert h.stamp.to_sec() >= last.get(topic, 0.0), topic
            last[topic] = h.stamp.to_sec()
            if topic == "/camera/image_raw/compressed":
                assert msg.format == "jpeg"
            if topic == "/joint_states":
                assert len(msg.name) == 12 and len(msg.position) == len(msg.velocity) == len(msg.effort) == 12
            if topic == "/foot_states":
                assert len(msg.contact) == len(msg.position) == 4
                for c, pm in zip(msg.contact, msg.penetration_mean):
                    assert (pm == -1.0) != c  # -1 exactly when not in contact
    # The same bag through the C++ rosbag API.
    out = subprocess.run(["rosrun", "sterling", "bag_check", path], capture_output=True, text=True, check=True).stdout
    rows = {}
    for line in out.splitlines():
        f = line.split()
        rows[f[1]] = dict(zip(f[2::2], f[3::2]))
    for topic, (typ, rate, frame) in expected.items():
        assert rows[topic]["type"] == typ
        assert int(rows[topic]["count"]) == info[topic].message_count
        assert rows[topic]["monotonic"] == "1"
        if frame:
            assert rows[topic]["frames"] == frame
    assert rows["/tf"]["frames"] == "odom>base_link"
    assert rows["/tf_static"]["frames"] == "base_link>camera_optical"


def test_jackal_bag_has_imu_and_wheel_odometry_only(tmp_path):
    import rosbag

    path = simulate(tmp_path, 2, "jackal.bag", robot="jackal")
    with rosbag.Bag(path) as bag:
        topics = set(bag.get_type_and_topic_info().topics)
    assert "/imu/data" in topics and "/odom" in topics and "/camera/image_raw/compressed" in topics
    assert "/joint_states" not in topics and "/foot_states" not in topics


def test_ground_marker_appears_at_its_projected_pixel(tmp_path):
    # A dark 0.2 m box footprint on a shadow-free sidewalk, 3 m ahead and 0.5 m left of the robot.
    path = write_world(tmp_path, """
        name: marker
        extent: [0, 0, 10, 10]
        texture_resolution: 100
        tile_size: 256
        default_terrain: cement_sidewalk
        obstacles:
          - {name: marker, center: [5.0, 5.5], size: [0.2, 0.2]}
    """)
    world = World(path)
    from sterling.sim.camera import CameraSim

    cam = CameraSim(SPOT, np.random.default_rng(0))
    img = cam.render(world, (2.0, 5.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.1)
    gray = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    dark = (gray < 70).astype(np.uint8)  # the footprint (45, 50, 55); slab joints stay above
    dark[:200] = 0  # ignore the sky and the far field
    n, labels, stats, centroids = cv2.connectedComponentsWithStats(dark)
    big = 1 + np.argmax(stats[1:, cv2.CC_STAT_AREA])
    expected = SPOT.camera.model().project(np.array([3.0, 0.5, 0.0]))
    assert np.linalg.norm(centroids[big] - expected) < 1.5, (centroids[big], expected)


def run_on(world, terrain, seconds=30.0, seed=1, robot=SPOT):
    """(IMU (n, 3) [gyro x, gyro y, acc z], knee efforts, penetrations) driving on one terrain."""
    reg = max(world.regions_of(terrain), key=lambda r: r.area)
    c = reg.polygon.mean(axis=0)
    sim = Simulator(world, robot, seed=seed, start=(c[0], c[1], 0.3), camera=False)
    policy = TeleopPolicy(world, np.random.default_rng(seed), region=reg)
    return record_ipt(sim, seconds, lambda: policy(sim.pose, sim.dt))


def record_ipt(sim, seconds, command):
    """(IMU (n, 3) [gyro x, gyro y, acc z], knee efforts, foot penetrations) over `seconds` of
    simulation with `command()` -> (v, w) every step."""
    imu, eff, pen = [], [], []
    for _ in range(int(seconds * sim.rate)):
        for e in sim.step(*command()):
            if e.kind == "imu":
                imu.append([e.data[2][0], e.data[2][1], e.data[1][2]])
            elif e.kind == "legs":
                eff.append(e.data[4][2::3])
            elif e.kind == "feet":
                pen += [p for p in e.data[4] if p >= 0]
    return np.array(imu), np.array(eff), np.array(pen)


def band_power(imu, fs, lo, hi, channel):
    n = int(2 * fs)
    f, _ = core.periodogram(imu[:n], fs)
    ps = np.mean([core.periodogram(imu[k:k + n], fs)[1] for k in range(0, len(imu) - n, n // 2)], axis=0)
    return ps[(f >= lo) & (f < hi), channel].sum() * fs / n


@pytest.fixture(scope="module")
def feel_world(tmp_path_factory):
    path = tmp_path_factory.mktemp("w") / "feel.yaml"
    regions = ["cement_sidewalk", "pebble_sidewalk", "red_bricks", "yellow_bricks", "grass", "bush", "marble_rocks"]
    lines = [f"  - {{name: {t}, terrain: {t}, polygon: [[{12 * i}, 0], [{12 * i + 10}, 0], [{12 * i + 10}, 10], [{12 * i}, 10]]}}"
             for i, t in enumerate(regions)]
    path.write_text("name: feel\nextent: [0, 0, 84, 10]\ntexture_resolution: 20\ntile_size: 64\n"
                    "default_terrain: dirt\nregions:\n" + "\n".join(lines) + "\n")
    return World(str(path))


def test_configured_feel_differences_show_in_the_spectra(feel_world):
    fs = SPOT.streams["imu"].rate
    runs = {t: run_on(feel_world, t) for t in ["cement_sidewalk", "pebble_sidewalk", "red_bricks", "yellow_bricks",
                                               "grass", "bush", "marble_rocks"]}
    # Pebble sidewalk has a 60 Hz vibration band that cement sidewalk lacks.
    assert band_power(runs["pebble_sidewalk"][0], fs, 50, 100, 2) > 3 * band_power(runs["cement_sidewalk"][0], fs, 50, 100, 2)
    # Marble rocks: impacts and unevenness (roll rate power) far above sidewalk.
    assert band_power(runs["marble_rocks"][0], fs, 0, 100, 0) > 3 * band_power(runs["cement_sidewalk"][0], fs, 0, 100, 0)
    # Grass vs bush (they look alike): bush sinks the feet much deeper and damps the impacts.
    assert np.mean(runs["bush"][2]) > 3 * np.mean(runs["grass"][2])
    assert band_power(runs["grass"][0], fs, 10, 30, 2) > 2 * band_power(runs["bush"][0], fs, 10, 30, 2)
    # Red and yellow bricks feel alike (they differ in look only).
    r = band_power(runs["red_bricks"][0], fs, 0, 100, 2) / band_power(runs["yellow_bricks"][0], fs, 0, 100, 2)
    assert 0.7 < r < 1.4


def test_vibration_grows_with_speed(feel_world):
    fs = SPOT.streams["imu"].rate
    powers = []
    for v in (0.4, 1.4):
        reg = feel_world.regions_of("pebble_sidewalk")[0]
        sim = Simulator(feel_world, SPOT, seed=3, start=(reg.polygon[0][0] + 1, 1.0, np.pi / 2), camera=False)
        imu = record_ipt(sim, 8.0, lambda: (v, 0.0))[0]
        powers.append(band_power(imu[400:], fs, 50, 100, 2))
    assert powers[1] > 3 * powers[0]


def test_look_alike_pairs_render_alike():
    lib = World("test_small").library
    res, size = 50, 256

    def mean_lab(img):
        return cv2.cvtColor(img, cv2.COLOR_BGR2LAB).reshape(-1, 3).astype(float).mean(axis=0)

    tile = {t: lib.tile(t, size, res, seed=1) for t in ("cement_sidewalk", "grass", "bush")}
    leaf_c, leaf_rank = lib.overlay_tile("leaves", size, res, seed=2)

    def leafy(img, d=0.75):
        out = img.copy()
        on = leaf_rank < d
        out[on] = leaf_c[on]
        return out

    d = lambda a, b: np.linalg.norm(mean_lab(a) - mean_lab(b))
    # Under dense leaves, sidewalk and grass look far more alike than bare sidewalk and grass.
    assert d(leafy(tile["cement_sidewalk"]), leafy(tile["grass"])) < 0.35 * d(tile["cement_sidewalk"], tile["grass"])
    # Grass and bush are both green foliage: closer to each other than grass is to sidewalk.
    assert d(tile["grass"], tile["bush"]) < 0.5 * d(tile["grass"], tile["cement_sidewalk"])


def test_sidewalk_look_varies_with_light():
    world = World("test_small")
    from sterling.sim.camera import CameraSim

    cam = CameraSim(SPOT, np.random.default_rng(4))
    means = []
    for k in range(30):  # the same place, over five minutes: clouds drift, exposure wanders
        img = cam.render(world, (1.0, 1.2, 0.0), (0.0, 0.0, 0.0), 10.0 * k, 10.0)
        means.append(img[300:, 200:440].mean())
    assert np.std(means) / np.mean(means) > 0.05


@pytest.mark.parametrize("body, match", [
    ("name: x\nextent: [0, 0, 10]\ndefault_terrain: grass\n", "extent: expected 4 numbers"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: lava\n", "default_terrain: unknown terrain 'lava'"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregions:\n  - {terrain: mud, polygon: [[0,0],[1,0],[1,1]]}\n",
     r"regions\[0\].terrain: unknown terrain 'mud'"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregions:\n  - {terrain: grass, polygon: [[0,0],[1,0]]}\n",
     r"regions\[0\].polygon: expected a list of at least 3"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregoins: []\n", "regoins: unknown key"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nevaluation: {start: [1, 1, 0], goal: [20, 1], preferences: [grass]}\n",
     "evaluation.goal: .* outside"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nevaluation: {start: [1, 1, 0], goal: [2, 1], preferences: [grass, grass]}\n",
     "ranked twice"),
    ("name: [unclosed\n", "invalid YAML at line"),
    ("name: x\nname: y\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\n", "key 'name' given twice"),
    ("name: sub/x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\n", "name: expected a plain file name"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregions:\n  - {terrain: grass, polygon: [[0,0],[.inf,0],[1,1]]}\n",
     r"regions\[0\].polygon: coordinates must be finite"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregions:\n  - {terrain: grass, polygon: [[0,0],[1.0e+12,0],[1,1]]}\n",
     r"regions\[0\].polygon: coordinates must be finite numbers of at most 1e6 m"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregions:\n  - {terrain: grass, polygon: [[0,0],[100000000000000000000,0],[1,1]]}\n",
     r"regions\[0\].polygon: coordinates must be finite numbers of at most 1e6 m"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nevaluation: {start: [1, 1, 0], goal: [2, 1], preferences: [[[grass]], bush]}\n",
     "preferences: expected terrain names"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nevaluation: {start: [1, 1, 0], goal: [2, 1], preferences: {}}\n",
     "preferences: expected a list of terrain names or a mapping"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nobstacles: [{name: box, center: [5, 5], size: [2, 2]}]\n"
     "evaluation: {start: [1, 1, 0], goal: [5.5, 5], preferences: [grass]}\n", "evaluation.goal: .* inside obstacle 'box'"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\ntrail: {origin: [1, 1], surfaces: []}\n",
     "trail.surfaces: expected at least one terrain"),
    ("name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregions:\n"
     + "".join(f"  - {{terrain: grass, polygon: [[{i % 10}, {i // 10 % 10}], [{i % 10 + 1}, {i // 10 % 10}], [{i % 10}, {i // 10 % 10 + 1}]]}}\n"
               for i in range(256)), "regions: 256 regions; at most 255"),
])
def test_malformed_world_names_file_key_and_problem(tmp_path, body, match):
    path = write_world(tmp_path, body, "bad")
    with pytest.raises(ConfigError, match=match) as err:
        World(path)
    assert str(err.value).startswith(path)


def test_a_world_file_that_is_not_utf8_or_is_a_folder_is_named_with_its_fault(tmp_path):
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("name: caf\xe9\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\n".encode("latin-1"))
    with pytest.raises(ConfigError, match=r"latin.yaml: <top level>: not UTF-8 text \(byte 0xe9"):
        World(str(latin))
    (tmp_path / "folder.yaml").mkdir()
    with pytest.raises(ConfigError, match="folder.yaml: <top level>: is a folder, not a YAML file"):
        World(str(tmp_path / "folder.yaml"))


def test_shared_world_is_reused_until_its_files_change(tmp_path):
    """World.shared (one World per worker process, its texture built once for all its jobs): the same
    object while the world file and its base say the same, a new one when either changes, and its
    texture is the one a fresh World builds."""
    base = write_world(tmp_path, "name: b\nextent: [0, 0, 6, 4]\ntexture_resolution: 20\ntile_size: 64\n"
                                 "default_terrain: grass\nregions:\n"
                                 "  - {terrain: dirt, polygon: [[1, 1], [3, 1], [3, 3], [1, 3]]}\n", "b")
    path = write_world(tmp_path, "base: b\nname: s\n", "s")
    a = World.shared(path)
    assert World.shared(path) is a
    tex = a.texture_image()
    np.testing.assert_array_equal(tex, World(path).texture_image())
    write_world(tmp_path, "base: b\nname: s\nappearance: {wetness: 0.5}\n", "s")
    b = World.shared(path)
    assert b is not a and b.appearance != a.appearance
    assert World.shared(path) is b
    write_world(tmp_path, open(base).read().replace("terrain: dirt", "terrain: mulch"), "b")  # the base only
    c = World.shared(path)
    assert c is not b and [r.terrain for r in c.regions] == ["mulch"]
    assert World.shared("test_small") is not c and World.shared("test_small") is World.shared("test_small")


def test_yaml_merge_keys_still_load(tmp_path):
    """`<<: *anchor` is not a key given twice (the duplicate-key check skips it)."""
    w = World(write_world(tmp_path, "name: m\nextent: [0, 0, 10, 10]\ndefault_terrain: grass\nregions:\n"
                                    "  - &sq {terrain: dirt, polygon: [[1, 1], [4, 1], [4, 4], [1, 4]]}\n"
                                    "  - {<<: *sq, terrain: mulch}\n", "m"))
    assert [r.terrain for r in w.regions] == ["dirt", "mulch"]


def test_a_base_world_is_found_beside_the_world_file(tmp_path):
    """A held-out pair outside config/worlds (park.yaml, park_shifted.yaml with `base: park`) loads."""
    held = tmp_path / "held"
    held.mkdir()
    write_world(held, "name: park\nextent: [0, 0, 12, 8]\ndefault_terrain: grass\nregions:\n"
                      "  - {terrain: dirt, polygon: [[1, 1], [5, 1], [5, 5], [1, 5]]}\n", "park")
    for base in ("park", "park.yaml"):
        w = World(write_world(held, f"base: {base}\nname: park_shifted\nappearance: {{wetness: 0.5}}\n", "park_shifted"))
        assert w.name == "park_shifted" and w.size == (12.0, 8.0) and [r.terrain for r in w.regions] == ["dirt"]


def test_a_folder_named_like_a_world_in_the_working_directory_does_not_hide_it(tmp_path, monkeypatch):
    """`simulate --world test_small --out test_small` run twice: the second run still finds the world."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "test_small").mkdir()
    (tmp_path / "spot").mkdir()
    assert World("test_small").path == os.path.join(CONFIG_DIR, "worlds", "test_small.yaml")
    assert load_robot("spot").path == os.path.join(CONFIG_DIR, "spot.yaml")


@pytest.mark.parametrize("section, value, match", [
    ("sim", "[1, 2]", "sim: expected a mapping"),
    ("sim", "{max_speed: fast}", "sim.max_speed: expected a number"),
    ("sim", "{max_speed: -1}", "sim.max_speed: must be >= 0.05"),
    ("sim", "{max_speed: .nan}", "sim.max_speed: must be finite"),
    ("sim", "{max_sped: 1.0}", "sim.max_sped: unknown key"),
    ("sim", "{odom_noise: 0.02}", "sim.odom_noise: expected a list of numbers"),
    ("sim", "{gait_frequency: [1, 2, 3]}", "sim.gait_frequency: expected 2 numbers"),
    ("sim", "{lighting: [1]}", "sim.lighting: expected a mapping"),
    ("sim", "{scan: {rate: 0}}", "sim.scan.rate: must be >= 0.5"),
    ("sim", "{scan: {beams: 1}}", "sim.scan.beams: must be >= 2"),
    # The costmap nodelet's keys, checked when the robot loads: a malformed one fails every command
    # that loads the robot (the geometric-only benchmark, which builds no costmap, too).
    ("costmap", "[1]", "costmap: expected a mapping"),
    ("costmap", "{novelty: 'yes'}", "costmap.novelty: expected true or false"),
    ("costmap", "{novel_cost: 1.5}", "costmap.novel_cost: must be <= 1.0"),
    ("costmap", "{min_valid_fraction: -0.1}", "costmap.min_valid_fraction: must be >= 0.0"),
    ("costmap", "{stride_px: 8.5}", "costmap.stride_px: expected an integer"),
    ("costmap", "{threads: 65}", "costmap.threads: must be <= 64"),
    ("costmap", "{frame: map}", "costmap.frame: must be one of"),
    ("costmap", "{frame: base_footprint}", "costmap.frame: must be one of"),  # not spot.yaml's base or odom frame
    ("costmap", "{preference_order: 2}", "costmap.preference_order: expected a string"),
    ("costmap", "{novel_costs: 1.0}", "costmap.novel_costs: unknown key"),
    # The BEV nodelet's ranges (ros_glue::loadBevSpec): the same file refused by both.
    ("bev", "{resolution: 128.0, x_min: 0.0, x_max: 101.0, half_width: 2.5}", "bev.x_max: must be <= 100.0"),
    ("bev", "{resolution: 128.0, x_min: -51.0, x_max: 5.0, half_width: 2.5}", "bev.x_min: must be >= -50.0"),
    ("bev", "{resolution: 128.0, x_min: 0.0, x_max: 5.0, half_width: 51.0}", "bev.half_width: must be <= 50.0"),
])
def test_a_robot_section_is_checked_key_by_key_naming_the_file(tmp_path, section, value, match):
    spot = yaml.safe_load(open(load_robot("spot").path))
    spot[section] = yaml.safe_load(value)
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(spot))
    with pytest.raises(ConfigError, match=match) as err:
        load_robot(str(path))
    assert str(err.value).startswith(str(path))


def test_a_robot_without_an_imu_stream_is_refused(tmp_path):
    spot = yaml.safe_load(open(load_robot("spot").path))
    del spot["ipt"]["streams"]["imu"]
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(spot))
    with pytest.raises(ConfigError, match=r"ipt.streams.imu: missing \(required\)"):
        load_robot(str(path))


def test_the_shipped_robots_sim_sections_are_read_as_written():
    for name in ("spot", "jackal"):
        robot = load_robot(name)
        raw = yaml.safe_load(open(robot.path))["sim"]
        for key, value in raw.items():
            if isinstance(value, dict):
                assert {k: robot.sim[key][k] for k in value} == value, (name, key)
            else:
                assert robot.sim[key] == value, (name, key)


def test_simulate_cli_reports_a_bad_world_and_writes_nothing(tmp_path):
    path = write_world(tmp_path, "name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: lava\n", "bad")
    out = tmp_path / "x.bag"
    p = subprocess.run(["/usr/bin/python3", "-m", "sterling", "simulate", "--world", path, "--minutes", "0.1",
                        "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 2
    assert f"{path}: default_terrain: unknown terrain 'lava'" in p.stderr
    assert not out.exists() and not list(tmp_path.glob("*.part"))


def test_all_shipped_worlds_load():
    names = sorted(f[:-5] for f in os.listdir(os.path.join(os.path.dirname(load_robot("spot").path), "worlds")))
    assert {"campus", "env1", "env2", "env3", "env4", "env5", "env6", "trail"} <= set(names)
    for name in names:
        w = World(name)
        labels, _ = w.label_map(resolution=2.0)
        assert labels.shape == (int(round(w.size[1] * 2)), int(round(w.size[0] * 2)))
        if name.startswith("env") or name == "trail":
            assert w.evaluation is not None
            ev = w.evaluation
            # The straight segment from start to goal crosses terrain less preferred than the best one.
            rank = ev.rank(next(iter(ev.preferences)))
            xs = np.linspace(ev.start[0], ev.goal[0], 200)
            ys = np.linspace(ev.start[1], ev.goal[1], 200)
            crossed = {w.library[w.label_at(x, y)].name for x, y in zip(xs, ys)}
            assert max(rank.get(t, len(rank)) for t in crossed) > 0, (name, crossed)


def _lag_correlation(img, mask, lag):
    """Autocorrelation of the grey texture at `lag` px along rows, inside the mask's bounding box
    (larger elements: higher)."""
    rows, cols = np.nonzero(mask)
    t = img[rows.min() + 8:rows.max() - 8, cols.min() + 8:cols.max() - 8].astype(float).mean(axis=2)
    t -= t.mean()
    return float((t[:, lag:] * t[:, :-lag]).mean() / (t * t).mean())


def _hsv_of(img, mask):
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV_FULL).astype(float)
    return hsv[mask]


@pytest.mark.parametrize("knob, stat", [
    # each knob moves a statistic of the base texture that ignoring the knob leaves where it was
    ("hue_deg: 40.0", lambda a, b, m: ((_hsv_of(b, m["grass"])[:, 0].mean() - _hsv_of(a, m["grass"])[:, 0].mean())
                                       * 360 / 256) > 20),
    ("brightness: 0.6", lambda a, b, m: b[m["cement_sidewalk"]].mean() < 0.75 * a[m["cement_sidewalk"]].mean()),
    ("saturation: 0.3", lambda a, b, m: _hsv_of(b, m["grass"])[:, 1].mean() < 0.6 * _hsv_of(a, m["grass"])[:, 1].mean()),
    ("element_scale: 3.0", lambda a, b, m: _lag_correlation(b, m["bush"], 4) > _lag_correlation(a, m["bush"], 4) + 0.08),
    ("detail_photos: false", lambda a, b, m: np.abs(b.astype(float) - a.astype(float))[m["grass"]].mean() > 3.0),
    ("wetness: 1.0", lambda a, b, m: b[m["cement_sidewalk"]].mean() < 0.85 * a[m["cement_sidewalk"]].mean()),
    ("colour_temperature: 3000.0", lambda a, b, m: (b[..., 2].mean() / b[..., 0].mean()) > 1.2 * (a[..., 2].mean() / a[..., 0].mean())),
    # a low sun: less light everywhere, and the shaded walk (30 % tree shadows) loses more than the
    # unshaded grass, its longer shadows now covering most of it
    ("sun_elevation_deg: 15.0", lambda a, b, m: (
        b[m["grass"]].mean() < 0.9 * a[m["grass"]].mean()
        and b[m["cement_sidewalk"]].mean() / a[m["cement_sidewalk"]].mean() < 0.95 * b[m["grass"]].mean() / a[m["grass"]].mean())),
    ("exposure_ev: -1.0", lambda a, b, m: abs(b[m["cement_sidewalk"]].mean() / a[m["cement_sidewalk"]].mean() - 0.5) < 0.02),
])
def test_a_shifted_world_renders_differently_with_the_same_labels(tmp_path, knob, stat):
    base = World("test_small")
    shifted = World(write_world(tmp_path, f"base: test_small\nname: shifted\nappearance: {{{knob}}}\n", "shifted"))
    la, _ = base.label_map(resolution=5.0)
    lb, _ = shifted.label_map(resolution=5.0)
    np.testing.assert_array_equal(la, lb)
    assert shifted.evaluation is not None and [r.name for r in shifted.regions] == [r.name for r in base.regions]
    a, b = base.texture_image(), shifted.texture_image()
    assert a.shape == b.shape
    # the texture's pixels per terrain (texture pixel -> world point -> label), away from region edges
    res, (h, w) = base.texture_resolution, a.shape[:2]
    ys, xs = np.mgrid[0:h:4, 0:w:4]
    wx, wy = base.tex_x_min + (xs + 0.5) / res, base.tex_y_max - (ys + 0.5) / res
    ok = (wx > base.x_min) & (wx < base.x_max) & (wy > base.y_min) & (wy < base.y_max)
    lab = np.full(xs.shape, -1)
    lab[ok] = [base.label_at(x, y) for x, y in zip(wx[ok], wy[ok])]
    full = {}
    for name in ("grass", "cement_sidewalk", "bush"):
        m = np.zeros((h, w), bool)
        m[ys[lab == base.library.names.index(name)], xs[lab == base.library.names.index(name)]] = True
        full[name] = m
    assert stat(a, b, full), knob
    # ignoring the knob (the identity shift) gives the base texture exactly
    same = World(write_world(tmp_path, "base: test_small\nname: same\nappearance: {}\n", "same"))
    np.testing.assert_array_equal(same.texture_image(), a)


def test_grass_length_changes_the_grass_blades_only(tmp_path):
    """At 100 px/m (test_small's 20 px/m draws every blade at the 3 px minimum)."""
    body = ("extent: [0, 0, 6, 3]\ntexture_resolution: 100\ntile_size: 256\nmargin: 0.0\nboundary_noise: 0.0\n"
            "default_terrain: grass\nregions:\n  - {name: b, terrain: bush, polygon: [[3, 0], [6, 0], [6, 3], [3, 3]]}\n")
    base = World(write_world(tmp_path, "name: g\n" + body, "g"))
    longer = World(write_world(tmp_path, "name: g2\nappearance: {grass_length: 3.0}\n" + body, "g2"))
    a, b = base.texture_image(), longer.texture_image()
    grass, bush = np.zeros(a.shape[:2], bool), np.zeros(a.shape[:2], bool)
    grass[20:-20, 20:280], bush[20:-20, 320:-20] = True, True
    assert _lag_correlation(b, grass, 6) > _lag_correlation(a, grass, 6) + 0.03  # measured +0.047; ignored: +0
    np.testing.assert_array_equal(a[bush], b[bush])


def test_a_base_world_must_exist_and_appearance_keys_are_checked(tmp_path):
    with pytest.raises(ConfigError, match="base: no_such_world"):
        World(write_world(tmp_path, "base: no_such_world\nname: x\n", "x"))
    with pytest.raises(ConfigError, match="appearance.hue: unknown key"):
        World(write_world(tmp_path, "base: test_small\nname: x\nappearance: {hue: 3}\n", "y"))
    with pytest.raises(ConfigError, match="appearance.wetness: must be <= 1.0"):
        World(write_world(tmp_path, "base: test_small\nname: x\nappearance: {wetness: 2}\n", "z"))


def straight_on(world, region_name, seconds=12.0, v=1.0, seed=4):
    """(IMU (n, 3), foot penetrations) driving straight at v m/s along a region's long axis."""
    reg = next(r for r in world.regions if r.name == region_name)
    x0, y0 = reg.polygon.min(axis=0)
    y1 = reg.polygon[:, 1].max()
    sim = Simulator(world, SPOT, seed=seed, start=(x0 + 1.0, 0.5 * (y0 + y1), 0.0), camera=False)
    imu, _, pen = record_ipt(sim, seconds, lambda: (v, 0.0))
    assert sim.world.region_at(*sim.pose[:2]).name == region_name  # stayed in the region
    return imu[400:], pen


def test_per_region_feel_changes_the_ipt_spectra(tmp_path):
    """Issue 12: a region's `feel` shifts its terrain's IPT response; the labels and the other
    regions are unchanged, and a region without `feel` feels exactly like the library's terrain."""
    world = World(write_world(tmp_path, """
name: feel_regions
extent: [0, 0, 20, 20]
texture_resolution: 20
tile_size: 64
default_terrain: dirt
regions:
  - {name: lawn, terrain: grass, polygon: [[0, 16.5], [20, 16.5], [20, 20], [0, 20]]}
  - {name: plain, terrain: pebble_sidewalk, polygon: [[0, 0], [20, 0], [20, 3.5], [0, 3.5]]}
  - {name: louder, terrain: pebble_sidewalk, polygon: [[0, 4], [20, 4], [20, 7.5], [0, 7.5]], feel: {vibration_gain: 2.0}}
  - {name: lower, terrain: pebble_sidewalk, polygon: [[0, 8], [20, 8], [20, 11.5], [0, 11.5]], feel: {vibration_frequency: 0.5}}
  - {name: softer_lawn, terrain: grass, polygon: [[0, 12], [20, 12], [20, 16], [0, 16]], feel: {sinkage: 2.0}}
""", "feel_regions"))
    pebbles = world.library["pebble_sidewalk"]
    assert {world.label_at(5, y) for y in (2, 6, 10)} == {pebbles.id}  # one terrain, one label
    assert {world.label_at(5, y) for y in (14, 18)} == {world.library["grass"].id}
    assert world.ground_at(5, 2)[1] == pebbles.feel
    fs = SPOT.streams["imu"].rate
    plain, louder, lower, lawn, softer = (straight_on(world, n) for n in ("plain", "louder", "lower", "lawn", "softer_lawn"))
    # The 60 Hz band (25 Hz wide) of pebble sidewalk: twice the rms is about four times the power ...
    high = band_power(plain[0], fs, 50, 75, 2)
    assert 3.0 < band_power(louder[0], fs, 50, 75, 2) / high < 5.0
    # ... half the frequency moves it to 30 Hz (12.5 Hz wide), out of the 50-75 Hz band and into 15-45 Hz ...
    assert band_power(lower[0], fs, 50, 75, 2) < 0.3 * high
    assert band_power(lower[0], fs, 15, 45, 2) - band_power(plain[0], fs, 15, 45, 2) > 0.5 * high
    assert np.mean(louder[1]) == pytest.approx(np.mean(plain[1]), rel=0.1)  # the feet feel the same
    # A softer lawn sinks the feet deeper, with the lawn's vibration.
    assert np.mean(softer[1]) > 1.7 * np.mean(lawn[1])
    assert band_power(softer[0], fs, 10, 30, 2) == pytest.approx(band_power(lawn[0], fs, 10, 30, 2), rel=0.2)


def test_world_and_region_feel_compose_and_keys_are_checked(tmp_path):
    world = World(write_world(tmp_path, """
name: feel_world
extent: [0, 0, 10, 10]
texture_resolution: 20
tile_size: 64
default_terrain: dirt
feel: {compliance: 0.2, impulse_rate: 2.0}
regions:
  - {name: g, terrain: grass, polygon: [[0, 0], [5, 0], [5, 10], [0, 10]], feel: {compliance: 0.5, impulse_rate: 1.5}}
""", "feel_world"))
    grass, dirt = world.library["grass"].feel, world.library["dirt"].feel
    g = world.ground_at(2, 5)[1]
    assert g.compliance == pytest.approx(min(1.0, grass.compliance + 0.7))
    assert g.impulse_rate == pytest.approx(grass.impulse_rate * 3.0)
    d = world.ground_at(8, 5)[1]  # the background: the world's shift only
    assert d.compliance == pytest.approx(min(1.0, dirt.compliance + 0.2))
    assert d.vibration == dirt.vibration
    with pytest.raises(ConfigError, match=r"feel_bad.yaml.*regions\[0\].*softness"):
        World(write_world(tmp_path, "name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: dirt\nregions:\n"
                          "  - {terrain: grass, polygon: [[0, 0], [5, 0], [5, 5]], feel: {softness: 1}}\n", "feel_bad"))
    with pytest.raises(ConfigError, match=r"feel_bad2.yaml.*vibration_gain"):
        World(write_world(tmp_path, "name: x\nextent: [0, 0, 10, 10]\ndefault_terrain: dirt\n"
                          "feel: {vibration_gain: -1}\n", "feel_bad2"))


@pytest.mark.parametrize("name, value, match", [
    ("scan", "false", r"/sim: scan: expected true or false, got 'false'"),  # bool("false") was True
    ("speed", "fast", r"/sim: speed: expected a number, got 'fast'"),
    ("speed", float("nan"), r"/sim: speed: must be finite"),
    ("speed", 0.0, r"/sim: speed: must be >= 0.01, got 0.0"),
    ("seed", 1.5, r"/sim: seed: expected an integer, got 1.5"),
    ("seed", 2**32, r"/sim: seed: must be <= 4294967295"),
    ("duration", -1.0, r"/sim: duration: must be >= 0.0, got -1.0"),
    ("cmd_timeout", True, r"/sim: cmd_timeout: expected a number, got True"),
    ("start", [1.0, 2.0], r"/sim: start: expected \[x m, y m, yaw deg\]"),
    ("start", [1.0, True, 0.0], r"/sim: start: expected a list of numbers"),
    ("world", 3, r"/sim: world: expected a string, got 3"),
    ("cmd_timout", 1.0, r"/sim: cmd_timout: unknown key"),  # a typo kept the default silently
])
def test_the_sim_nodes_parameters_are_typed_and_bounded(name, value, match):
    from sterling.config import ConfigError
    from sterling.sim.node import node_params

    with pytest.raises(ConfigError, match=match):
        node_params({name: value}, "/sim")
    p = node_params({"seed": 3, "start": [1, 2, 90], "speed": 2.0}, "/sim")
    assert p["seed"] == 3 and p["scan"] is True and p["publish_clock"] is True  # speed != 1: its own /clock
    assert p["start"] == (1.0, 2.0, pytest.approx(math.pi / 2)) and p["world"] == "campus"
    assert node_params({}, "/sim")["publish_clock"] is False and node_params({}, "/sim")["start"] is None
