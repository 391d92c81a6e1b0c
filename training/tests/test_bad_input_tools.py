"""The offline tools answer bad input with one line naming the file and the fault, a non-zero exit
code and no output left behind (issue 15): export, simulate, drive, dataset shards, rank.

Everything here runs on tiny hand-made files (no simulation, no training); the one ROS test starts
`drive` once and stops it with a signal.
"""
import json
import logging
import os
import signal
import subprocess
import time
import uuid

import numpy as np
import pytest
import torch
import yaml

PY = "/usr/bin/python3"
TRAINING = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PX = 64
IMU = (5, 3)  # bins, channels of the fake IMU spectrum


def sterling(*args, timeout=120, env=None):
    """`python3 -m sterling ARGS` in a subprocess (the real exit code and stderr)."""
    e = dict(os.environ if env is None else env)
    e["PYTHONPATH"] = TRAINING + os.pathsep + e.get("PYTHONPATH", "")
    return subprocess.run([PY, "-m", "sterling", *args], capture_output=True, text=True, timeout=timeout, env=e)


@pytest.fixture
def cli(caplog, capsys):
    """In-process `sterling.cli.main(ARGS)` -> (exit code, everything it logged and printed)."""
    from sterling.cli import main

    def run(*args):
        caplog.clear()
        with caplog.at_level(logging.INFO):
            try:
                rc = main(list(args))
            except SystemExit as exc:  # argparse errors
                rc = exc.code
        out = capsys.readouterr()
        return rc, caplog.text + out.out + out.err

    return run


def one_error_line(text):
    """The ERROR lines of a log: exactly one, no traceback."""
    assert "Traceback" not in text, text
    errors = [l for l in text.splitlines() if "ERROR" in l.split()[:2]]  # caplog's and the CLI's format
    assert len(errors) == 1, text
    return errors[0]


# --- tiny inputs ------------------------------------------------------------------------------------

def write_shard(path, n=6, px=PX, imu=IMU, arrays=None, meta=None):
    """A shard folder in extract's format (meta.json + .npy arrays), 3 viewpoints per sample."""
    rng = np.random.default_rng(0)
    os.makedirs(path, exist_ok=True)
    a = {
        "patches": rng.integers(1, 255, (3 * n, px, px, 3), dtype=np.uint8),
        "patch_offsets": np.arange(0, 3 * n + 1, 3, dtype=np.int64),
        "pose": np.zeros((n, 3)), "stamp": np.arange(n, dtype=np.float64), "speed": np.ones(n, np.float32),
        "label": np.zeros(n, np.int16), "overlay": np.zeros(n, bool), "n_patches": np.full(n, 3, np.int16),
        "psd_imu": rng.uniform(0, 1, (n, *imu)).astype(np.float32),
    }
    a.update(arrays or {})
    for k, v in a.items():
        if v is not None:
            np.save(os.path.join(path, k + ".npy"), v)
    m = {"robot": "spot", "samples": n, "patch_px": px, "patch_m": 0.5, "terrain_names": ["grass"],
         "streams": {"imu": {"topic": "/imu/data", "rate": 200.0, "channels": imu[1], "bins": imu[0]}}, "format": 1}
    m.update(meta or {})
    with open(os.path.join(path, "meta.json"), "w") as f:
        json.dump({k: v for k, v in m.items() if v is not None}, f)
    return path


def write_model(path, px=PX):
    """A run's model.pt as `train` writes it (untrained weights)."""
    import dataclasses

    from sterling.train import Model, TrainConfig

    cfg = TrainConfig()
    ipt_dims = {"imu": IMU[0] * IMU[1]}
    model = Model(cfg, px, ipt_dims)
    torch.save({"config": dataclasses.asdict(cfg), "patch_px": px, "patch_m": 0.5, "streams": ["imu"],
                "ipt_dims": ipt_dims, "ipt_stats": {"imu": (np.zeros(IMU).tolist(), np.ones(IMU).tolist())},
                "terrain_names": ["grass"], "model": model.state_dict(), "history": []}, path)
    return path


def write_utility(path, model_path, dim=64, hidden=64):
    """A fit-utility output; `dim` = the feature size its head takes. The first file format (the
    paper head rescaled by cost_lo / cost_hi), which every version of load_utility reads."""
    g = torch.Generator().manual_seed(0)
    head = {"net.0.weight": torch.randn(hidden, dim, generator=g) * 0.1, "net.0.bias": torch.zeros(hidden),
            "net.2.weight": torch.randn(1, hidden, generator=g) * 0.1, "net.2.bias": torch.zeros(1),
            "cost_lo": torch.tensor(0.2), "cost_hi": torch.tensor(0.9)}
    torch.save({"head": head, "model": os.path.abspath(model_path), "clusters": "c.yaml", "preferences": "p.yaml",
                "order": "0>1", "tiers": [[0], [1]], "tiers_majority_terrain": None,
                "report": {"train_agreement": 1.0}, "config": {}}, path)
    return path


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad_input")
    f = {"root": root, "shard": write_shard(str(root / "data" / "a.shard"))}
    f["model"] = write_model(str(root / "model.pt"))
    f["model32"] = write_model(str(root / "model32.pt"), px=32)
    f["utility"] = write_utility(str(root / "utility.pt"), f["model"])
    f["utility32"] = write_utility(str(root / "utility_dim32.pt"), f["model"], dim=32)
    good = open(f["model"], "rb").read()
    (root / "junk.pt").write_bytes(b"this is not a torch file\n" * 10)
    (root / "truncated_model.pt").write_bytes(good[: len(good) // 2])
    util = open(f["utility"], "rb").read()
    (root / "truncated_utility.pt").write_bytes(util[: len(util) // 2])
    torch.save({"weights": torch.zeros(3), "epoch": 1}, root / "random_dict.pt")
    torch.save(torch.zeros(4), root / "tensor.pt")
    info = torch.load(f["model"])
    info["model"] = {k: v for k, v in info["model"].items() if not k.startswith("visual.fc")}
    torch.save(info, root / "missing_weights.pt")
    return f


# --- 1. export -----------------------------------------------------------------------------------------

EXPORT_CASES = {
    # name: (--model, --utility, path named in the message, fault in the message)
    "model missing": ("nothing.pt", "utility.pt", "nothing.pt", "no such file"),
    "model not torch": ("junk.pt", "utility.pt", "junk.pt", "not a torch file"),
    "model truncated": ("truncated_model.pt", "utility.pt", "truncated_model.pt", "truncated or corrupt"),
    "utility as model": ("utility.pt", "utility.pt", "utility.pt", "a fit-utility output, not a run's model.pt"),
    "random dict as model": ("random_dict.pt", "utility.pt", "random_dict.pt", "not a run's model.pt (no config"),
    "tensor as model": ("tensor.pt", "utility.pt", "tensor.pt", "not a run's model.pt (a Tensor"),
    "model weights missing": ("missing_weights.pt", "utility.pt", "missing_weights.pt", "missing visual.fc.weight"),
    "model a folder": ("data", "utility.pt", "data", "is a folder"),
    "utility missing": ("model.pt", "nothing.pt", "nothing.pt", "no such file"),
    "utility not torch": ("model.pt", "junk.pt", "junk.pt", "not a torch file"),
    "utility truncated": ("model.pt", "truncated_utility.pt", "truncated_utility.pt", "truncated or corrupt"),
    "model as utility": ("model.pt", "model.pt", "model.pt", "a run's model.pt, not a fit-utility output"),
    "random dict as utility": ("model.pt", "random_dict.pt", "random_dict.pt", "not a fit-utility output (no head"),
    "feature dim mismatch": ("model.pt", "utility_dim32.pt", "utility_dim32.pt", "takes 32-d features"),
    "patch size mismatch": ("model32.pt", "utility.pt", "model32.pt", "32 px patches"),
}


@pytest.mark.parametrize("case", list(EXPORT_CASES))
def test_export_refuses_bad_model_and_utility_files(files, cli, case):
    model, utility, named, fault = EXPORT_CASES[case]
    root = files["root"]
    out = root / "out" / "sterling.pt"
    rc, text = cli("export", "--model", str(root / model), "--utility", str(root / utility), "--data",
                   str(root / "data"), "--out", str(out))
    line = one_error_line(text)
    assert rc == 2, text
    assert f"{root / named}:" in line and fault in line, line
    assert not (root / "out").exists()  # not even the folder: the inputs are checked first


def test_export_bad_input_end_to_end_and_good_input_still_exports(files):
    root = files["root"]
    out = root / "out_e2e" / "sterling.pt"
    p = sterling("export", "--model", str(root / "truncated_model.pt"), "--utility", str(root / "utility.pt"),
                 "--data", str(root / "data"), "--out", str(out))
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert f"{root / 'truncated_model.pt'}: truncated or corrupt" in p.stderr
    assert not out.exists()
    p = sterling("export", "--model", files["model"], "--utility", files["utility"], "--data", str(root / "data"),
                 "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert out.exists() and [f.name for f in out.parent.iterdir()] == ["sterling.pt"]


# --- 2. simulate's numeric arguments --------------------------------------------------------------------

SIMULATE_CASES = [
    ("--minutes", ["--minutes", "-1"]), ("--minutes", ["--minutes", "0"]), ("--minutes", ["--minutes", "nan"]),
    ("--minutes", ["--minutes", "inf"]), ("--minutes", ["--minutes", "x"]),
    ("--scale", ["--recipe", "paper", "--scale", "0"]), ("--scale", ["--recipe", "paper", "--scale", "-0.5"]),
    ("--scale", ["--recipe", "paper", "--scale", "nan"]), ("--trajectories", ["--recipe", "paper", "--trajectories", "0"]),
    ("--seed", ["--minutes", "1", "--seed", "-3"]), ("--start", ["--minutes", "1", "--start", "1,nan,0"]),
]


@pytest.mark.parametrize("option,args", SIMULATE_CASES, ids=[" ".join(a) for _, a in SIMULATE_CASES])
def test_simulate_refuses_nonsensical_numbers(tmp_path, option, args):
    out = tmp_path / "bags" / "x.bag"
    p = sterling("simulate", "--world", "test_small", "--terrains", "grass", *args, "--out", str(out), timeout=60)
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr
    assert f"argument {option}:" in p.stderr and ("must be" in p.stderr or "expected" in p.stderr), p.stderr
    assert not out.exists() and not (tmp_path / "bags").exists()


# --- 3. drive -------------------------------------------------------------------------------------------

@pytest.fixture
def no_roslaunch(monkeypatch):
    import sterling.drive
    from sterling.export import model_check_path

    popen = sterling.drive.subprocess.Popen

    def refuse(*a, **k):
        argv = a[0] if a else k.get("args")
        if argv and argv[0] == model_check_path():  # the C++ loader's check, before anything is launched
            return popen(*a, **k)
        raise AssertionError(f"drive started a process: {argv}")

    monkeypatch.setattr(sterling.drive.subprocess, "Popen", refuse)


@pytest.mark.parametrize("case", ["no model", "missing model", "junk model", "model.pt instead of an export"])
def test_drive_refuses_a_missing_or_invalid_model_before_roslaunch(files, cli, no_roslaunch, tmp_path, case):
    root = files["root"]
    model = {"no model": None, "missing model": root / "nothing.pt", "junk model": root / "junk.pt",
             "model.pt instead of an export": root / "model.pt"}[case]
    out = tmp_path / "drive"
    rc, text = cli("drive", "--world", "env1", "--out", str(out), *(["--model", str(model)] if model else []))
    line = one_error_line(text)
    assert rc == 2, text
    if model is None:
        assert "--model" in line and "--geometric" in line, line
    else:
        assert f"{model}:" in line, line
        assert {"missing model": "no such file"}.get(case, "not an exported TorchScript cost model") in line, line
    assert not out.exists()


def test_export_and_drive_refuse_a_model_the_costmap_nodelets_loader_refuses(cli, no_roslaunch, tmp_path):
    """The C++ loader (model_check, the costmap nodelet's TorchCostModel) checks more than Python
    reads (here patch_m > 0): export refuses and writes nothing; an export whose metadata was edited
    afterwards passes Python's check but not the robot's, and drive refuses it before roslaunch."""
    import torch

    from sterling.export import METADATA, export_model
    from sterling.models import RankHead, VisualEncoder

    torch.manual_seed(0)
    with pytest.raises(RuntimeError, match=r"bad.pt: the costmap nodelet's loader refuses the export: .*patch_m must be > 0"):
        export_model(VisualEncoder().eval(), RankHead().eval(), str(tmp_path / "bad.pt"),
                     {"patch_px": 64, "patch_m": -0.5, "method": "test"}, np.zeros((2, 64, 64, 3), np.uint8))
    assert os.listdir(tmp_path) == []  # no output, no .part left
    good = str(tmp_path / "good.pt")
    export_model(VisualEncoder().eval(), RankHead().eval(), good, {"patch_px": 64, "patch_m": 0.5, "method": "test"},
                 np.zeros((2, 64, 64, 3), np.uint8))
    extra = {METADATA: ""}
    m = torch.jit.load(good, _extra_files=extra)
    meta = json.loads(extra[METADATA])
    meta["patch_m"] = -0.5
    edited = str(tmp_path / "edited.pt")
    torch.jit.save(m, edited, _extra_files={METADATA: json.dumps(meta)})
    out = tmp_path / "drive"
    rc, text = cli("drive", "--world", "env1", "--out", str(out), "--model", edited)
    line = one_error_line(text)
    assert rc == 2 and f"{edited}: the costmap nodelet's loader refuses it" in line and "patch_m must be > 0" in line, line
    assert not out.exists()


@pytest.mark.parametrize("args", [["--speed", "0"], ["--speed", "nan"], ["--timeout", "-5"]])
def test_drive_refuses_nonsensical_numbers(cli, no_roslaunch, tmp_path, args):
    rc, text = cli("drive", "--geometric", *args, "--out", str(tmp_path / "d"))
    assert rc == 2 and f"argument {args[0]}:" in text and "must be" in text, text


@pytest.mark.parametrize("args, problem", [
    (["--robot", "nope"], "nope.yaml: <top level>: file not found"),
    (["--variant", "nope"], "evaluation.preferences: no variant 'nope'"),
])
def test_drive_refuses_an_unknown_robot_or_variant_before_roslaunch(cli, no_roslaunch, tmp_path, args, problem):
    """roslaunch given a robot file it cannot find ended before its master was up, and drive waited
    for the master for ever; an unknown variant was refused only after the whole drive."""
    rc, text = cli("drive", "--geometric", "--world", "env1", *args, "--out", str(tmp_path / "d"))
    assert rc == 2 and problem in one_error_line(text), text


def test_drive_reports_a_launch_that_ends_before_its_master(tmp_path, monkeypatch):
    """roslaunch exiting before its master answers is an error naming the log, not a wait."""
    import sterling.drive

    class Ended:
        returncode = 1

        def poll(self):
            return 1

    monkeypatch.setenv("ROS_MASTER_URI", "http://127.0.0.1:9")  # nothing listens on the discard port
    with pytest.raises(RuntimeError, match=r"roslaunch ended \(exit 1\) before its master was up \(see .*roslaunch.log\)"):
        sterling.drive._run(None, "default", Ended(), str(tmp_path), 10.0, 1.0, ([], logging.INFO))


def test_a_stop_signal_while_waiting_for_the_master_is_not_swallowed(tmp_path, monkeypatch):
    """rosgraph.is_master_online's bare `except:` ate the Interrupted of a Ctrl-C that arrived while
    drive waited for roslaunch's master (seen in CI: the drive then ran to its end)."""
    import rosgraph

    import sterling.drive
    from sterling.interrupt import Interrupted

    class Running:
        returncode = None

        def poll(self):
            return None

    class Master:
        def __init__(self, *a, **k):
            pass

        def getPid(self):
            raise Interrupted(signal.SIGINT)

    monkeypatch.setattr(rosgraph, "Master", Master)
    with pytest.raises(Interrupted):
        sterling.drive._run(None, "default", Running(), str(tmp_path), 10.0, 1.0, ([], logging.INFO))


@pytest.mark.parametrize("args, problem", [(["--trials", "0"], "argument --trials: must be an integer in [1, 1000]"),
                                           (["--trials", "1001"], "argument --trials: must be an integer in [1, 1000]"),
                                           (["--workers", "0"], "argument --workers: must be an integer >= 1")])
def test_benchmark_refuses_zero_trials_or_workers(cli, tmp_path, args, problem):
    rc, text = cli("benchmark", "--train", str(tmp_path), "--work", str(tmp_path / "w"), *args)
    assert rc == 2 and problem in text, text
    assert not (tmp_path / "w").exists()


def test_a_benchmark_config_with_two_envs_of_one_name_is_refused(tmp_path):
    from sterling.bench.config import BenchmarkConfig
    from sterling.config import ConfigError

    path = tmp_path / "bench.yaml"
    for a, b in (("x", "x"), ("'6 (a)'", "'6 a'")):  # one name, or one picture (env_6_a.png)
        path.write_text(f"envs:\n  - {{name: {a}, world: env1}}\n  - {{name: {b}, world: env2}}\n")
        with pytest.raises(ConfigError, match=r"bench.yaml: envs\[1\].name: .* names the same env"):
            BenchmarkConfig.load(str(path))


def _proc_table():
    """pid -> (pgid, environ bytes, cmdline) of this user's processes (no psutil)."""
    table = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                stat = f.read()
            with open(f"/proc/{d}/environ", "rb") as f:
                environ = f.read()
            with open(f"/proc/{d}/cmdline", "rb") as f:
                cmdline = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if fields[0] == "Z":
            continue
        table[int(d)] = (int(fields[2]), environ, cmdline)
    return table


def _wait_for(cond, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        v = cond()
        if v:
            return v
        time.sleep(0.2)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def test_drive_takes_a_world_and_a_robot_by_relative_path(tmp_path):
    """A held-out world and robot file given relative to the working directory reach the simulator
    and the nodelets (roslaunch runs its nodes in ROS_HOME, and sterling.launch read only
    config/ROBOT.yaml): the geometric planner drives test_small's goal through sim.launch."""
    from sterling.config import CONFIG_DIR

    work = tmp_path / "held_out"
    work.mkdir()
    (work / "world.yaml").write_text(open(os.path.join(CONFIG_DIR, "worlds", "test_small.yaml")).read())
    # Its own base frame: the simulator publishes `body`, so the nodelets drive only if they read this
    # file too (with config/spot.yaml's base_link the planner refuses every odometry message).
    spot = open(os.path.join(CONFIG_DIR, "spot.yaml")).read()
    assert "base_frame: base_link" in spot
    (work / "robot.yaml").write_text(spot.replace("base_frame: base_link", "base_frame: body"))
    env = dict(os.environ, PYTHONPATH=TRAINING + os.pathsep + os.environ.get("PYTHONPATH", ""),
               ROS_HOME=str(tmp_path / "ros_home"))
    p = subprocess.run([PY, "-m", "sterling", "drive", "--world", "world.yaml", "--robot", "robot.yaml", "--geometric",
                        "--timeout", "60", "--out", "out"], cwd=work, capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0 and "goal REACHED" in p.stdout, p.stdout + p.stderr
    assert f"world:={work}/world.yaml" in p.stderr and f"config:={work}/robot.yaml" in p.stderr, p.stderr


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT-in-background"])
def test_drive_stops_roslaunch_master_and_nodes_when_killed(tmp_path, sig):
    """drive in its own process group, stopped once roslaunch runs the simulator; nothing it started
    may survive it. SIGINT is sent with SIGINT ignored at start, as for `cmd &` in a script."""
    tag = uuid.uuid4().hex
    marker = f"STERLING_TEST_DRIVE={tag}".encode()  # inherited by roslaunch, the master and every node
    env = dict(os.environ, ROS_HOME=str(tmp_path / "ros"), ROS_LOG_DIR=str(tmp_path / "ros" / "log"),
               PYTHONPATH=TRAINING + os.pathsep + os.environ.get("PYTHONPATH", ""), STERLING_TEST_DRIVE=tag)
    ignore_sigint = (lambda: signal.signal(signal.SIGINT, signal.SIG_IGN)) if sig == signal.SIGINT else None
    proc = subprocess.Popen([PY, "-m", "sterling", "drive", "--world", "env1", "--geometric", "--timeout", "60",
                             "--out", str(tmp_path / "drive")], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=ignore_sigint)

    def ours():
        return {pid: v for pid, v in _proc_table().items() if marker in v[1].split(b"\0") and pid != proc.pid}

    try:
        _wait_for(lambda: proc.poll() is not None or (
            any("rosmaster" in v[2] for v in ours().values()) and any("sim_node" in v[2] for v in ours().values())),
            90, "roslaunch to start the master and the simulator")
        assert proc.poll() is None, proc.stdout.read().decode()
        started = ours()
        assert len({v[0] for v in started.values()}) > 1  # roslaunch puts every node in its own group
        proc.send_signal(sig)
        try:
            output = proc.communicate(timeout=60)[0].decode()
        except subprocess.TimeoutExpired:
            raise AssertionError("drive did not exit within 60 s of the signal") from None
        # Everything it started is gone (a SIGKILLed process may need a moment to be reaped).
        leftovers = {}
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            table = _proc_table()
            leftovers = {pid: v[2] for pid, v in table.items()
                         if marker in v[1].split(b"\0") or v[0] == proc.pid}
            if not leftovers:
                break
            time.sleep(0.2)
        assert not leftovers, f"left running: {leftovers}"
        assert proc.returncode == 128 + sig, output
        assert "Traceback" not in output and f"interrupted ({sig.name})" in output, output
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in ours():  # clean up after a failure: only the processes this test started
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass


# --- 4. dataset shards -------------------------------------------------------------------------------

def _shard_cases(root):
    n = 6
    good = write_shard(str(root / "good.shard"))
    cases = {}

    def case(name, fault, **kw):
        cases[name] = (write_shard(str(root / (name.replace(" ", "_") + ".shard")), **kw), fault)

    case("truncated patches", "patches.npy: truncated or not a .npy file")
    p = os.path.join(cases["truncated patches"][0], "patches.npy")
    data = open(p, "rb").read()
    open(p, "wb").write(data[: len(data) // 3])
    case("not an npy", "label.npy: truncated or not a .npy file")
    open(os.path.join(cases["not an npy"][0], "label.npy"), "wb").write(b"garbage" * 10)
    case("bad meta json", "meta.json: not valid JSON")
    open(os.path.join(cases["bad meta json"][0], "meta.json"), "w").write("{not json")
    case("meta not a mapping", "meta.json: expected a JSON object")
    open(os.path.join(cases["meta not a mapping"][0], "meta.json"), "w").write("[1, 2]")
    case("missing samples key", "meta.json: samples is missing", meta={"samples": None})
    case("missing streams key", "meta.json: streams is missing", meta={"streams": None})
    case("missing label", "label.npy is missing", arrays={"label": None})
    case("missing psd", "psd_imu.npy is missing", arrays={"psd_imu": None})
    case("patches wrong shape", "patches.npy: shape (18, 32, 32, 3), expected (P, 64, 64, 3) uint8",
         arrays={"patches": np.zeros((18, 32, 32, 3), np.uint8)})
    case("patches wrong dtype", "patches.npy: dtype float32, expected uint8",
         arrays={"patches": np.zeros((18, PX, PX, 3), np.float32)})
    case("label wrong length", "label.npy: shape (4,), expected (6,)", arrays={"label": np.zeros(4, np.int16)})
    case("offsets past the patches", "patch_offsets.npy: must rise from 0 to 18",
         arrays={"patch_offsets": np.arange(0, 4 * n + 1, 4, dtype=np.int64)})
    case("psd wrong shape", "psd_imu.npy: shape (6, 4, 3), expected (6, 5, 3)",
         arrays={"psd_imu": np.zeros((n, 4, 3), np.float32)})
    nan_psd = np.random.default_rng(1).uniform(0, 1, (n, *IMU)).astype(np.float32)
    nan_psd[2, 1, 0] = np.nan
    nan_psd[4, 0, 2] = np.inf
    case("psd not finite", "psd_imu.npy: 2 samples with NaN or infinite values (the first: sample 2)",
         arrays={"psd_imu": nan_psd})
    case("speed not finite", "speed.npy: 1 NaN or infinite values",
         arrays={"speed": np.array([1, 1, np.nan, 1, 1, 1], np.float32)})
    cases["not a shard"] = (str(root / "empty.shard"), "not a dataset shard (no meta.json)")
    os.makedirs(cases["not a shard"][0])
    return good, cases


@pytest.fixture(scope="module")
def shards(tmp_path_factory):
    return _shard_cases(tmp_path_factory.mktemp("shards"))


def test_every_corrupt_shard_raises_an_error_naming_it_and_the_fault(shards):
    from sterling.data.dataset import Dataset, ShardError

    good, cases = shards
    assert len(Dataset.load([good])) == 6
    wrong = []
    for name, (path, fault) in cases.items():
        try:
            Dataset.load([good, path])
        except ShardError as exc:
            msg = str(exc)
            if not (msg.startswith(f"{path}") and fault in msg and "\n" not in msg):
                wrong.append(f"{name}: {msg}")
            continue
        except Exception as exc:  # noqa: BLE001 - the point of the test
            wrong.append(f"{name}: {type(exc).__name__}: {exc}")
            continue
        wrong.append(f"{name}: loaded without an error")
    assert not wrong, "\n".join(wrong)


def test_shards_of_different_layouts_are_refused_by_name(tmp_path):
    from sterling.data.dataset import Dataset, ShardError

    a = write_shard(str(tmp_path / "a.shard"))
    b = write_shard(str(tmp_path / "b.shard"), imu=(7, 3))
    c = write_shard(str(tmp_path / "c.shard"), px=32)
    with pytest.raises(ShardError, match=r"b\.shard: psd_imu.npy holds \(7, 3\) per sample, .*a\.shard.* \(5, 3\)"):
        Dataset.load([a, b])
    with pytest.raises(ShardError, match=r"c\.shard: 32 px patches, .*a\.shard.* 64 px"):
        Dataset.load([a, c])
    with pytest.raises(ShardError, match="no samples"):
        Dataset.load([write_shard(str(tmp_path / "empty.shard"), n=0)])


@pytest.mark.parametrize("command", ["train", "cluster", "fit-utility", "evaluate", "export", "train-cost"])
def test_commands_that_read_shards_print_the_shard_error_as_one_line(files, shards, cli, tmp_path, command):
    good, cases = shards
    bad, fault = cases["truncated patches"]
    m, u = files["model"], files["utility"]
    cl = tmp_path / "cl"
    cl.mkdir()
    (cl / "clusters.yaml").write_text(yaml.safe_dump({"k": 2, "centers": [[0.0] * 64] * 2,
                                                      "clusters": [{"id": 0}, {"id": 1}]}))
    (cl / "preferences.yaml").write_text(yaml.safe_dump({"k": 2, "order": "0>1"}))
    out = str(tmp_path / "out")
    args = {
        "train": ["train", good, bad, "--out", out, "--epochs", "1"],
        "cluster": ["cluster", "--model", m, "--data", good, bad, "--out", out],
        "fit-utility": ["fit-utility", "--model", m, "--clusters", str(cl), "--preferences",
                        str(cl / "preferences.yaml"), "--data", good, bad, "--out", out],
        "evaluate": ["evaluate", "--train", good, "--val", good, bad, "--out", out],
        "export": ["export", "--model", m, "--utility", u, "--data", good, bad, "--out", out],
        "train-cost": ["train-cost", good, bad, "--method", "rca", "--out", out],
    }[command]
    rc, text = cli(*args)
    line = one_error_line(text)
    assert rc == 2, text
    assert f"{command}: {bad}: {fault}" in line, line
    assert not os.path.exists(out)  # not even an empty run folder


# --- 5. rank --------------------------------------------------------------------------------------------

@pytest.fixture
def clusters(tmp_path, monkeypatch):
    import sterling.rank

    opened = []

    def fake_serve(cl, out, port=0, ready=None):
        opened.append(out)
        return sterling.rank.save_preferences(out, cl, [[0, 1], [2]], "web")

    monkeypatch.setattr(sterling.rank, "serve", fake_serve)
    folder = tmp_path / "cl"
    folder.mkdir()
    entries = [{"id": c, "size": 4, "image": f"cluster_{c}.png", "examples": [], "majority_terrain": t}
               for c, t in enumerate(["grass", "bush", "cement_sidewalk"])]
    (folder / "clusters.yaml").write_text(yaml.safe_dump({"k": 3, "centers": [[0.0]] * 3, "clusters": entries}))
    return folder, opened


@pytest.mark.parametrize("option,value,problem", [
    ("--order", "", "is empty"), ("--order", "   ", "is empty"), ("--order", "2>>0=1", "malformed"),
    ("--order", "a>b>c", "malformed"), ("--order", "0>1>", "malformed"), ("--order", "0,1,2", "malformed"),
    ("--order-terrains", "", "is empty"), ("--order-terrains", " ", "is empty"),
    ("--order-terrains", "grass>>bush", "malformed"), ("--order-terrains", "grass>bush>", "malformed"),
    ("--order-terrains", "=grass>bush", "malformed"), ("--order-terrains", "grass>bush=grass", "appears twice"),
])
def test_rank_refuses_a_blank_or_malformed_order_without_opening_the_page(clusters, cli, option, value, problem):
    folder, opened = clusters
    rc, text = cli("rank", "--clusters", str(folder), option, value)
    line = one_error_line(text)
    assert rc == 2, text
    assert f"{option} {value!r}" in line and problem in line, line
    syntax = "e.g. 2>0=3>1" if option == "--order" else "e.g. cement_sidewalk>grass=dirt>bush"
    assert syntax in line, line
    assert not opened and not (folder / "preferences.yaml").exists()


def test_rank_opens_the_page_only_without_an_order(clusters, cli):
    folder, opened = clusters
    rc, text = cli("rank", "--clusters", str(folder), "--order", "0>1", "--order-terrains", "grass>bush")
    assert rc == 2 and "not allowed with argument" in text and not opened, text
    rc, text = cli("rank", "--clusters", str(folder), "--order-terrains", "cement_sidewalk>grass=dirt>bush")
    assert rc == 0 and not opened, text
    assert yaml.safe_load((folder / "preferences.yaml").read_text())["order"] == "2>0>1"
    rc, text = cli("rank", "--clusters", str(folder))
    assert rc == 0 and opened == [str(folder / "preferences.yaml")], text


# --- 6. configuration values of the wrong type ------------------------------------------------------------

@pytest.mark.parametrize("command,section,key,value,problem", [
    ("train", "train", "threads", "two", "train.threads must be an integer, got 'two'"),
    ("train", "train", "epochs", 1.5, "train.epochs must be an integer, got 1.5"),
    ("train", "train", "augment", 1, "train.augment must be true or false, got 1"),
    ("train", "train", "weight_decay", "a lot", "train.weight_decay must be a number, got 'a lot'"),
    ("cluster", "cluster", "k_max", "ten", "cluster.k_max must be an integer, got 'ten'"),
    ("cluster", "cluster", "k_max", 1, "cluster.k_max must be >= 2 (got 1)"),
    ("fit-utility", "utility", "epochs", 2.5, "utility.epochs must be an integer, got 2.5"),
    ("fit-utility", "utility", "lr", [1], "utility.lr must be a finite number, got [1]"),
    ("extract", "extract", "max_patches", 0, "1 <= min_patches <= max_patches"),
    ("extract", "extract", "sample_spacing", "0.2m", "extraction.sample_spacing must be a number, got '0.2m'"),
])
def test_a_config_value_of_the_wrong_type_is_one_line_naming_the_file_and_key_and_nothing_is_written(
        files, cli, tmp_path, command, section, key, value, problem):
    config = tmp_path / "training.yaml"
    config.write_text(yaml.safe_dump({section: {key: value}}))
    out = str(tmp_path / "out")
    shard, model = files["shard"], files["model"]
    args = {
        "train": ["train", shard, "--out", out, "--epochs", "1"],
        "cluster": ["cluster", "--model", model, "--data", shard, "--out", out],
        "fit-utility": ["fit-utility", "--model", model, "--clusters", str(tmp_path), "--preferences",
                        str(tmp_path / "preferences.yaml"), "--data", shard, "--out", out],
        "extract": ["extract", str(tmp_path / "drive.bag"), "--out", out],
    }[command]
    if command == "train":
        args.remove("--epochs"), args.remove("1")  # the option would override the YAML's epochs
    rc, text = cli(*args, "--config", str(config))
    line = one_error_line(text)
    assert rc == 2, text
    assert f"{config}: {section}:" in line and problem in line, line
    assert not os.path.exists(out)


def test_yaml_1_1_numbers_without_a_dot_are_read_as_the_numbers_they_are(tmp_path):
    """PyYAML reads `lr: 1e-3` as the string '1e-3': a float setting takes it as 0.001, not a TypeError later."""
    from sterling.pipeline import UtilityConfig
    from sterling.train import TrainConfig

    assert TrainConfig.from_dict(yaml.safe_load("weight_decay: 5e-5\nepochs: 10.0")).weight_decay == 5e-5
    assert TrainConfig.from_dict({"epochs": 10.0}).epochs == 10
    assert isinstance(TrainConfig.from_dict({"lr": 1}).lr, float)
    config = tmp_path / "training.yaml"
    config.write_text("utility:\n  lr: 1e-3\n  epochs: 30\n")
    cfg = UtilityConfig.load(str(config))
    assert cfg.lr == 1e-3 and isinstance(cfg.lr, float) and cfg.epochs == 30


def test_errors_cross_process_boundaries_and_calibrate_names_a_bad_world_instead_of_hanging(cli, tmp_path):
    """ConfigError / InputError / TierSeparationError pickle with their fields (a multiprocessing pool
    whose worker error cannot be unpickled hangs for ever: calibrate did with an unknown world)."""
    import pickle

    from sterling.config import ConfigError
    from sterling.io import InputError
    from sterling.utility import TierSeparationError

    for e in (ConfigError("a.yaml", "train.lr", "must be > 0"), InputError("f.npy", "truncated"),
              TierSeparationError("tiers 0 and 1 overlap", {"gap": 0.1}, "| tier |")):
        again = pickle.loads(pickle.dumps(e))
        assert type(again) is type(e) and str(again) == str(e) and again.__dict__ == e.__dict__
    out = tmp_path / "cal"
    rc, text = cli("calibrate", "--out", str(out), "--trials", "1", "--worlds", "nowhere", "--weights", "100",
                   "--workers", "2")
    line = one_error_line(text)
    assert rc == 2 and "nowhere.yaml" in line and "file not found" in line, line
    rc, text = cli("calibrate", "--out", str(out), "--trials", "0")
    assert rc == 2 and "--trials" in text, text
    assert not out.exists()


@pytest.mark.parametrize("content,problem", [
    (b"PK\x03\x04 half of a zip", "truncated or corrupt torch file"),
    (b"not a checkpoint at all", "not a torch file"),
    ("dict", "not a training checkpoint"),
])
def test_train_resume_names_a_damaged_checkpoint(files, cli, tmp_path, content, problem):
    run = tmp_path / "run"
    run.mkdir()
    ckpt = run / "checkpoint.pt"
    if content == "dict":
        torch.save({"epoch": 3}, str(ckpt))
    else:
        ckpt.write_bytes(content)
    rc, text = cli("train", files["shard"], "--out", str(run), "--epochs", "1", "--resume")
    line = one_error_line(text)
    assert rc == 2 and f"{ckpt}: {problem}" in line, line
    assert not (run / "model.pt").exists()


def test_a_file_output_that_is_a_folder_is_refused_before_the_work(files, cli, tmp_path):
    folder = tmp_path / "existing"
    folder.mkdir()
    rc, text = cli("train-cost", files["shard"], "--method", "rca", "--out", str(folder), "--epochs", "1")
    line = one_error_line(text)
    assert rc == 2 and f"{folder}: is a folder; --out is the file to write" in line, line
    assert os.listdir(folder) == []


@pytest.mark.parametrize("bags", [1, 2], ids=["one-bag", "two-worker-processes"])
def test_sigterm_mid_write_leaves_no_temporary_file_and_no_output(tmp_path, bags):
    """`kill` (SIGTERM) stops a command as Ctrl-C does: the bag being written is a `.part` file
    until it is complete; the signal removes it, and the exit code says which signal. With two bags
    in two worker processes (`--recipe --workers 2`), the parent stops both workers and each removes
    its own `.part` file."""
    out = tmp_path / "bags"
    e = dict(os.environ, PYTHONPATH=TRAINING + os.pathsep + os.environ.get("PYTHONPATH", ""))
    where = ["--world", "test_small", "--out", str(out / "x.bag")] if bags == 1 else [
        "--recipe", "paper", "--world", "test_terrains", "--terrains", "grass", "--trajectories", "2", "--workers", "2",
        "--out", str(out)]
    proc = subprocess.Popen([PY, "-m", "sterling", "simulate", "--minutes", "5", *where],
                            env=e, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        _wait_for(lambda: proc.poll() is not None or len(list(out.glob("**/.*.part"))) >= bags, 120,
                  f"simulate to start writing {bags} bag(s)")
        assert proc.poll() is None, proc.stdout.read().decode()
        proc.send_signal(signal.SIGTERM)
        output = proc.communicate(timeout=60)[0].decode()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, output
    assert "Traceback" not in output and "interrupted (SIGTERM)" in output, output
    time.sleep(1.0)  # a worker the parent terminated has removed its file before it exited; nothing lingers
    assert [f for f in out.rglob("*") if f.is_file()] == [], list(out.rglob("*"))


def test_an_ignored_sighup_stays_ignored_under_nohup_and_handlers_are_restored():
    from sterling.interrupt import Interrupted, signals_interrupt

    before = {s: signal.getsignal(s) for s in (signal.SIGHUP, signal.SIGTERM)}
    try:
        signal.signal(signal.SIGHUP, signal.SIG_IGN)  # as nohup leaves it
        with signals_interrupt():
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            with pytest.raises(Interrupted) as got:
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1.0)  # the handler runs at the next bytecode
            assert got.value.signum == signal.SIGTERM
        assert signal.getsignal(signal.SIGTERM) == before[signal.SIGTERM]
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
    finally:
        for s, h in before.items():
            signal.signal(s, h)


# --- 7. the files between the steps, seeds and outputs (session 25's review) ----------------------------

def _clusters_file(folder, text):
    folder.mkdir(exist_ok=True)
    (folder / "clusters.yaml").write_text(text)
    return folder


@pytest.mark.parametrize("text,problem", [
    ("k: 2\ncenters: [[0, 0]\n", "invalid YAML at line"),
    ("", "expected a mapping, got NoneType"),
    ("k: two\ncenters: [[0.0]]\nclusters: [{id: 0}]\n", "k: expected a positive integer"),
    ("k: 2\ncenters: [[0.0], [.nan]]\nclusters: [{id: 0}, {id: 1}]\n", "centers: expected 2 rows of finite numbers"),
    ("k: 2\ncenters: [[0.0], [1.0]]\nclusters: [{id: 0}, {id: 0}]\n", "clusters: expected one entry per cluster with ids 0..1"),
], ids=["bad yaml", "empty", "k not a number", "nan centre", "ids twice"])
def test_a_damaged_clusters_file_is_one_line_naming_it(cli, tmp_path, text, problem):
    folder = _clusters_file(tmp_path / "cl", text)
    rc, text_out = cli("rank", "--clusters", str(folder), "--order", "0>1")
    line = one_error_line(text_out)
    assert rc == 2 and str(folder / "clusters.yaml") in line and problem in line, line
    assert not (folder / "preferences.yaml").exists()


@pytest.mark.parametrize("text,problem", [('order: "0>1\n', "invalid YAML"), ("- 0\n- 1\n", "expected a mapping"),
                                          ("order: 0>1\nk: many\n", "k: expected a positive integer")])
def test_a_damaged_preferences_file_is_one_line_naming_it(tmp_path, text, problem):
    from sterling.config import ConfigError
    from sterling.rank import load_preferences

    (tmp_path / "p.yaml").write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_preferences(str(tmp_path / "p.yaml"))
    assert str(exc.value).startswith(str(tmp_path / "p.yaml")) and problem in str(exc.value), exc.value


@pytest.mark.parametrize("args,problem", [
    (["train", "X", "--out", "O", "--seed", str(2**64)], "argument --seed: must be an integer in [0, 4294967295]"),
    (["fit-utility", "--model", "m", "--clusters", "c", "--preferences", "p", "--data", "X", "--out", "o",
      "--seed", "-1"], "argument --seed: must be an integer in [0, 4294967295]"),
    (["rank", "--clusters", "c", "--port", "70000"], "argument --port: must be an integer in [0, 65535]"),
])
def test_seeds_and_ports_out_of_range_are_refused_by_the_option(cli, args, problem):
    rc, text = cli(*args)
    assert rc == 2 and problem in text, text


def test_seed_lists_and_config_seeds_out_of_range_are_refused(cli, tmp_path):
    from sterling.cli.common import parse_seeds
    from sterling.config import SEED_MAX
    from sterling.train import TrainConfig

    assert parse_seeds("2,0,1") == [0, 1, 2] and parse_seeds(f"0,{SEED_MAX}") == [0, SEED_MAX]
    assert parse_seeds(f"0,{SEED_MAX + 1}") is None and parse_seeds("-1") is None
    with pytest.raises(ValueError, match=r"train.seed must be a seed in \[0, 2\*\*32 - 1\], got 18446744073709551616"):
        TrainConfig.from_dict({"seed": 2**64})
    rc, text = cli("hike", "--train", "X", "--work", str(tmp_path / "w"), "--out", str(tmp_path / "o"),
                   "--seeds", f"0,{2**70}")
    assert rc == 2 and "--seeds must be comma-separated integers in [0, 2**32 - 1]" in text, text
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", [".inf", ".nan", "-.inf"])
def test_an_integer_config_key_that_is_not_finite_is_named_with_its_file(tmp_path, value):
    from sterling.bench.hike import HikeConfig
    from sterling.config import ConfigError

    here = os.path.dirname(TRAINING)
    text = open(os.path.join(here, "config", "hike.yaml")).read()
    assert "\nepochs: 20" in text
    path = tmp_path / "hike.yaml"
    path.write_text(text.replace("\nepochs: 20", f"\nepochs: {value}"))
    with pytest.raises(ConfigError) as exc:
        HikeConfig.load(str(path))
    assert str(exc.value).startswith(f"{path}: epochs: must be finite"), exc.value


def test_an_output_below_a_file_is_refused_before_the_work_naming_the_output(files, cli, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    out = blocker / "sub" / "model.pt"
    rc, text = cli("train-cost", files["shard"], "--method", "rca", "--out", str(out), "--epochs", "1")
    line = one_error_line(text)
    assert rc == 2 and f"{out}: cannot be written: {blocker} is not a folder" in line, line
    assert ".part" not in line
    from sterling.io import InputError, atomic_write_text

    with pytest.raises(InputError, match=f"^{out}: cannot be written"):
        atomic_write_text(str(out), "x")


def test_train_refuses_a_folder_that_holds_an_earlier_run_and_keeps_it(files, cli, tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    earlier = open(files["model"], "rb").read()
    (run / "model.pt").write_bytes(earlier)
    (run / "losses.csv").write_text("epoch,loss\n1,2.0\n")
    rc, text = cli("train", files["shard"], "--out", str(run), "--epochs", "1", "--batch-size", "4")
    line = one_error_line(text)
    assert rc == 2 and f"{run}: holds an earlier run (model.pt): --resume continues it" in line, line
    assert sorted(os.listdir(run)) == ["losses.csv", "model.pt"] and (run / "model.pt").read_bytes() == earlier
    rc, text = cli("train", files["shard"], "--out", str(run), "--epochs", "1", "--batch-size", "4", "--resume")
    assert rc == 2 and "holds a finished run's model.pt and no checkpoint.pt to resume from" in one_error_line(text)
    assert (run / "model.pt").read_bytes() == earlier


def test_train_stops_on_a_non_finite_loss_and_writes_no_model(files, cli, tmp_path, monkeypatch):
    import sterling.train

    def diverged(*args, **kwargs):
        z = args[0]
        return z.sum() * float("nan"), {}

    monkeypatch.setattr(sterling.train, "sterling_loss", diverged)
    out = tmp_path / "run"
    rc, text = cli("train", files["shard"], "--out", str(out), "--epochs", "2", "--batch-size", "4")
    line = one_error_line(text)
    assert rc == 2 and "the loss is nan at epoch 1, step 1 (diverged" in line, line
    assert not (out / "model.pt").exists() and not (out / "checkpoint.pt").exists()


def test_cluster_refuses_an_earlier_result_and_too_few_samples_and_leaves_nothing_when_it_fails(
        files, cli, tmp_path, monkeypatch):
    import sterling.cluster

    done = _clusters_file(tmp_path / "done", "k: 2\n")
    rc, text = cli("cluster", "--model", files["model"], "--data", files["shard"], "--out", str(done))
    line = one_error_line(text)
    assert rc == 2 and f"{done}: holds the clusters of an earlier run" in line, line
    tiny = write_shard(str(tmp_path / "tiny.shard"), n=2)
    rc, text = cli("cluster", "--model", files["model"], "--data", tiny, "--out", str(tmp_path / "t"))
    line = one_error_line(text)
    assert rc == 2 and "2 samples: k-means needs at least 3" in line and tiny in line, line
    assert not (tmp_path / "t").exists()

    # Interrupted while writing its pictures: nothing at --out, no temporary folder beside it.
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sterling.cluster, "write_cluster_tsne", interrupted)
    out = tmp_path / "c"
    rc, _ = cli("cluster", "--model", files["model"], "--data", files["shard"], "--out", str(out), "--k-max", "3")
    assert rc == 130 and sorted(os.listdir(tmp_path)) == ["done", "tiny.shard"]
    # Into an existing folder left by an interrupted run: its stale pictures are replaced.
    monkeypatch.undo()
    out.mkdir()
    (out / "cluster_7.png").write_bytes(b"stale")
    (out / "notes.txt").write_text("mine")
    rc, text = cli("cluster", "--model", files["model"], "--data", files["shard"], "--out", str(out), "--k-max", "3")
    assert rc == 0, text
    names = set(os.listdir(out))
    k = yaml.safe_load((out / "clusters.yaml").read_text())["k"]
    assert names == {"clusters.yaml", "clusters.png", "tsne.png", "notes.txt", *{f"cluster_{c}.png" for c in range(k)}}


def test_train_cost_refuses_a_malformed_terrain_order_before_reading_the_data(cli, tmp_path):
    out = tmp_path / "c.pt"
    for order, problem in (("grass>>bush", "malformed"), ("bush>grass>bush", "appears twice")):
        rc, text = cli("train-cost", str(tmp_path / "no_such.shard"), "--method", "supervised",
                       "--order-terrains", order, "--out", str(out), "--epochs", "1")
        line = one_error_line(text)
        assert rc == 2 and f"--order-terrains {order!r}" in line and problem in line, line
    assert not out.exists()


def test_export_refuses_a_damaged_novelty_shard_instead_of_exporting_without_novelty(files, shards, cli, tmp_path):
    good, cases = shards
    bad, fault = cases["truncated patches"]
    out = tmp_path / "m.pt"
    rc, text = cli("export", "--model", files["model"], "--utility", files["utility"], "--data", good,
                   "--novelty-data", bad, "--out", str(out))
    line = one_error_line(text)
    assert rc == 2 and f"{bad}: {fault}" in line, line
    assert not out.exists()


def test_a_damaged_exported_model_in_the_benchmark_is_named(files, tmp_path):
    from sterling.bench.trial import CostSource
    from sterling.io import InputError

    path = tmp_path / "sterling_r0.pt"
    path.write_bytes(b"PK\x03\x04" + b"\0" * 100)
    with pytest.raises(InputError, match=f"^{path}: not an exported TorchScript cost model"):
        CostSource("sterling", str(path))


def test_long_jobs_report_progress_in_the_log_when_stderr_is_not_a_terminal(caplog, monkeypatch):
    """Under nohup or CI tqdm draws nothing: a 10-minute hike was silent between its first and last line."""
    import sterling.progress
    from sterling.progress import LogProgress, progress_bar

    bar = progress_bar(1146, "hike sterling seed 0", unit="m")  # pytest's stderr is not a terminal
    assert isinstance(bar, LogProgress)
    clock = [100.0]
    monkeypatch.setattr(sterling.progress.time, "monotonic", lambda: clock[0])
    bar = LogProgress(1146, "hike sterling seed 0", unit="m", period=60.0)
    with caplog.at_level(logging.INFO, logger="sterling.progress"):
        for _ in range(5):  # 5 updates in 50 s: nothing yet
            clock[0] += 10.0
            bar.update(100)
        assert not caplog.records
        clock[0] += 15.0
        bar.set_postfix(loss="0.5")
        bar.update(73)
    assert [r.getMessage() for r in caplog.records] == ["hike sterling seed 0: 573/1146 m (50 %) after 65 s; loss 0.5"]


@pytest.mark.parametrize("args,problem", [
    (["evaluate", "--train", "X", "--val", "X", "--out", "O", "--seeds", "0,0"], "evaluate: --seeds expects distinct seeds"),
    (["evaluate", "--train", "X", "--val", "X", "--out", "O", "--methods", "sterling,sterling"],
     "evaluate: --methods lists a method twice"),
    (["simulate", "--world", "test_small", "--out", "O"], "simulate: --minutes is required"),
])
def test_option_mistakes_found_by_the_command_exit_2_like_the_others(cli, args, problem):
    rc, text = cli(*args)
    assert rc == 2 and problem in one_error_line(text), text
