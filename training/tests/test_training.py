"""Offline training commands on tiny simulated bags: each runs and its output loads."""
import json
import os
import shutil
import subprocess
import threading

import numpy as np
import pytest
import torch

import sterling._core as core
from sterling.data.dataset import Dataset, normalise_ipt
from sterling.losses import sterling_loss, vicreg
from sterling.robot import load_robot

PY = "/usr/bin/python3"
PREF = "cement_sidewalk>grass>bush"


def run(*args, check=True):
    p = subprocess.run([PY, "-m", "sterling", *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"sterling {' '.join(args)} exited {p.returncode}:\n{p.stderr[-3000:]}")
    return p


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """Bags (one train + one val trajectory per terrain, 40 s each) and their shards."""
    root = tmp_path_factory.mktemp("train")
    run("simulate", "--recipe", "paper", "--world", "test_terrains", "--trajectories", "2", "--scale", str(40 / 300),
        "--seed", "3", "--out", str(root / "bags"))
    run("extract", str(root / "bags" / "train"), "--out", str(root / "train"))
    run("extract", str(root / "bags" / "val"), "--out", str(root / "val"))
    return root


# --- the loss --------------------------------------------------------------------------------------

def reference_vicreg(a, b):
    """VICReg written out in numpy from the paper's definitions."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    n, d = a.shape
    inv = np.mean((a - b) ** 2)

    def v(z):
        return np.mean(np.maximum(0.0, 1.0 - np.sqrt(z.var(axis=0, ddof=1) + 1e-4)))

    def c(z):
        zc = z - z.mean(axis=0)
        cov = zc.T @ zc / (n - 1)
        return (np.sum(cov ** 2) - np.sum(np.diag(cov) ** 2)) / d

    return 25.0 * inv + 25.0 * (v(a) + v(b)) + 1.0 * (c(a) + c(b))


def test_vicreg_equals_an_independent_computation():
    g = torch.Generator().manual_seed(0)
    a = torch.randn(32, 16, generator=g) * 0.7
    b = a + 0.3 * torch.randn(32, 16, generator=g)
    i = torch.randn(32, 16, generator=g) * 1.5
    total, parts = vicreg(a, b)
    assert abs(float(total) - reference_vicreg(a, b)) < 1e-4 * reference_vicreg(a, b)
    full, p = sterling_loss(a, b, i, "vi+mm", "paper")
    expect = reference_vicreg(a, b) + 0.5 * (reference_vicreg(a, i) + reference_vicreg(b, i))
    assert abs(float(full) - expect) < 1e-4 * expect
    assert abs(float(sterling_loss(a, b, i, "vi+mm", "code")[0]) - 0.5 * expect) < 1e-4 * expect
    assert abs(float(sterling_loss(a, b, None, "vi")[0]) - reference_vicreg(a, b)) < 1e-3
    assert set(p) == {"vi", "mm"}


# --- extraction -------------------------------------------------------------------------------------

def test_torch_threads_hold_openblas_to_one_thread_and_follow_omp_num_threads(monkeypatch):
    """sterling/threads.py: OpenBLAS's own pool (which torch.set_num_threads does not reach, and whose
    idle workers spin) is held to one thread wherever torch's threads are set; 0 threads means
    OMP_NUM_THREADS when set (test.sh's share per pytest process), else the cores per rank."""
    import ctypes

    from sterling.threads import default_threads, set_torch_threads

    blas = ctypes.CDLL("libopenblas.so.0")  # Debian's torch BLAS (libblas.so.3 -> OpenBLAS)
    blas.openblas_set_num_threads(2)
    assert blas.openblas_get_num_threads() == 2
    before = torch.get_num_threads()
    try:
        monkeypatch.setenv("OMP_NUM_THREADS", "3")
        assert default_threads() == 3 and default_threads(ranks=2) == 3
        assert set_torch_threads(0) == 3 and torch.get_num_threads() == 3
        assert blas.openblas_get_num_threads() == 1
        monkeypatch.delenv("OMP_NUM_THREADS")
        cores = os.cpu_count() or 1
        assert default_threads() == cores and default_threads(ranks=2) == max(1, cores // 2)
        monkeypatch.setenv("OMP_NUM_THREADS", "none")  # not a count: ignored
        assert default_threads() == cores
        assert set_torch_threads(1) == 1 and torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_extraction_matches_the_core_on_the_same_messages(data):
    import rosbag

    shard = sorted((data / "train").glob("grass_*.shard"))[0]
    meta = json.loads((shard / "meta.json").read_text())
    ds = Dataset.load([str(shard)])
    assert len(ds) > 20 and ds.n_patches.min() >= 2 and ds.n_patches.max() <= 20
    robot = load_robot("spot")
    k = len(ds) // 2
    t = float(np.load(shard / "stamp.npy")[k])
    imu, frames = [], []
    with rosbag.Bag(meta["bag"]) as bag:
        for topic, msg, _ in bag.read_messages(topics=["/imu/data"]):
            if msg.header.stamp.to_sec() <= t + 1e-9:
                imu.append((msg.angular_velocity.x, msg.angular_velocity.y, msg.linear_acceleration.z))
    # IPT: the stored spectrum is the core's periodogram of the last 2 s of IMU messages.
    _, psd = core.periodogram(np.array(imu[-400:]), 200.0)
    np.testing.assert_allclose(ds.psd["imu"][k], psd, rtol=1e-5, atol=1e-7 * psd.max())
    # Label: the ground truth under the robot.
    assert ds.terrain_names[ds.label[k]] == "grass"
    # Patches: RGB, 64 x 64, partly valid (invalid pixels are black), newest viewpoint first.
    p = ds.patches(k)
    assert p.shape[1:] == (64, 64, 3) and p.dtype == np.uint8
    assert (p.reshape(len(p), -1, 3).any(axis=2).mean(axis=1) >= 0.5).all()
    assert robot.patch["px"] == 64


def test_extract_is_resumable_and_reports_bad_bags(data, tmp_path):
    bags = data / "bags" / "train"
    out = tmp_path / "shards"
    good = sorted(bags.glob("*.bag"))[0]
    truncated = tmp_path / "truncated.bag"
    truncated.write_bytes(good.read_bytes()[: 200000])
    empty = tmp_path / "empty.bag"
    import rosbag

    rosbag.Bag(str(empty), "w").close()
    jackal = tmp_path / "jackal.bag"
    run("simulate", "--world", "test_small", "--robot", "jackal", "--minutes", "0.05", "--out", str(jackal))
    p = run("extract", str(good), str(truncated), str(empty), str(jackal), "--out", str(out), check=False)
    assert p.returncode == 1
    assert f"{truncated}:" in p.stderr
    assert f"{empty}: no messages for camera" in p.stderr
    assert f"{jackal}: no messages for" in p.stderr and "IPT stream 'legs' (/joint_states)" in p.stderr
    assert (out / (good.stem + ".shard") / "meta.json").exists()  # the good bag still finished
    assert not list(out.glob(".*.part"))
    p = run("extract", str(good), "--out", str(out))
    assert "shard exists, skipped" in p.stderr


def test_extract_writes_the_same_shards_in_one_or_two_processes(data, tmp_path):
    """`extract --workers 2` extracts one bag per process: the shards equal one process's, array by
    array. Two bags of one file name (they would write the same shard) are refused before any work."""
    bags = sorted((data / "bags" / "train").glob("*.bag"))[:2]
    p = run("extract", *map(str, bags), "--out", str(tmp_path / "one"), "--workers", "1")
    run("extract", *map(str, bags), "--out", str(tmp_path / "two"), "--workers", "2")
    names = sorted(d.name for d in (tmp_path / "one").iterdir())
    assert names == sorted(b.stem + ".shard" for b in bags) == sorted(d.name for d in (tmp_path / "two").iterdir())
    for name in names:
        files = sorted(f.name for f in (tmp_path / "one" / name).iterdir())
        assert files == sorted(f.name for f in (tmp_path / "two" / name).iterdir())
        for f in files:
            if f.endswith(".npy"):
                assert np.array_equal(np.load(tmp_path / "one" / name / f), np.load(tmp_path / "two" / name / f)), f
    assert "2 shard(s)" in p.stderr
    twin = tmp_path / "elsewhere" / bags[0].name
    twin.parent.mkdir()
    twin.write_bytes(bags[0].read_bytes())
    p = run("extract", str(bags[0]), str(twin), "--out", str(tmp_path / "three"), check=False)
    line = next((l for l in p.stderr.splitlines() if "would both be extracted to" in l), "")
    assert p.returncode == 2 and str(bags[0]) in line and str(twin) in line, p.stderr
    assert not (tmp_path / "three").exists()


def test_wrong_config_key_names_the_file_and_key(data, tmp_path):
    cfg = tmp_path / "training.yaml"
    cfg.write_text("train:\n  epochz: 3\n")
    p = run("train", str(data / "train"), "--out", str(tmp_path / "run"), "--config", str(cfg), check=False)
    assert p.returncode == 2
    assert f"{cfg}: train: unknown train option(s): epochz" in p.stderr
    from sterling.data.dataset import ShardError

    with pytest.raises(ShardError, match="nothing: no such shard or folder"):
        Dataset.load([str(tmp_path / "nothing")])
    p = run("train", str(tmp_path / "nothing"), "--out", str(tmp_path / "run"), check=False)
    assert p.returncode == 2 and "no such shard or folder" in p.stderr


# --- training, evaluation and the preference pipeline --------------------------------------------------

def test_training_is_deterministic_and_resumable_after_a_kill(data, tmp_path):
    import signal
    import time

    args = [str(data / "train"), "--epochs", "3", "--batch-size", "32", "--seed", "4"]
    a, b = tmp_path / "a", tmp_path / "b"
    run("train", *args, "--out", str(a))
    assert (a / "losses.csv").exists() and (a / "losses.png").exists() and (a / "checkpoint.pt").exists()
    # Kill a second run as soon as its first checkpoint exists, then resume it.
    proc = subprocess.Popen([PY, "-m", "sterling", "train", *args, "--out", str(b)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while not (b / "checkpoint.pt").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done = torch.load(b / "checkpoint.pt")["epoch"]
    assert 1 <= done <= 3
    p = run("train", *args, "--out", str(b), "--resume")
    assert f"after epoch {done}" in p.stderr or done == 3
    ha = torch.load(a / "model.pt")["history"]
    hb = torch.load(b / "model.pt")["history"]
    assert len(ha) == len(hb) == 3
    assert [r["loss"] for r in ha] == [r["loss"] for r in hb]  # seeded: identical to the uninterrupted run
    # Resuming with another configuration is refused.
    p = run("train", str(data / "train"), "--epochs", "4", "--batch-size", "32", "--seed", "4", "--out", str(b),
            "--resume", check=False)
    assert p.returncode != 0 and "another configuration" in p.stderr


def test_photometric_augmentation_is_one_lighting_gain_per_patch_and_channel(data, tmp_path):
    from sterling.augment import photometric
    from sterling.train import TrainConfig

    g = torch.Generator().manual_seed(0)
    x = torch.rand(16, 3, 8, 8, generator=g) * 0.4 + 0.05  # dark enough that no gain below 2 clips
    y = photometric(x, torch.Generator().manual_seed(1), 0.2, 0.05)
    ratio = (y / x).flatten(2)
    assert torch.allclose(ratio, ratio[..., :1].expand_as(ratio), rtol=1e-5)  # one gain per patch and channel
    gains = ratio[..., 0]
    assert gains.std(dim=0).min() > 0.05  # patches differ (exposure)
    assert (gains / gains.mean(dim=1, keepdim=True)).std(dim=1).min() > 1e-3  # channels differ (white balance)
    assert torch.equal(photometric(x, torch.Generator().manual_seed(1), 0.0, 0.0), x)
    bright = photometric(torch.full((64, 3, 4, 4), 0.95), torch.Generator().manual_seed(2), 0.5, 0.1)
    assert bright.max() <= 1.0 and bright.min() >= 0.0 and bright.max() == 1.0  # clipped, and clipping happens
    for bad in (-0.1, 1.5, True, "0.1"):
        with pytest.raises(ValueError, match="photometric_exposure"):
            TrainConfig(photometric_exposure=bad).validate()
    # Through the command: recorded in the run's config, and it changes what the encoder sees (the loss).
    args = [str(data / "train"), "--epochs", "1", "--batch-size", "32", "--seed", "4"]
    run("train", *args, "--out", str(tmp_path / "plain"))
    run("train", *args, "--photometric-exposure", "0.3", "--photometric-white-balance", "0.05",
        "--out", str(tmp_path / "lit"))
    assert "photometric_exposure: 0.3" in (tmp_path / "lit" / "config.yaml").read_text()
    plain = torch.load(tmp_path / "plain" / "model.pt")["history"][0]["loss"]
    lit = torch.load(tmp_path / "lit" / "model.pt")["history"][0]["loss"]
    assert plain != lit
    p = run("train", *args, "--photometric-exposure", "-1", "--out", str(tmp_path / "bad"), check=False)
    assert p.returncode == 2 and "photometric_exposure must be in [0, 1]" in p.stderr


def test_short_training_clusters_terrains_well_above_chance(data, tmp_path):
    out = tmp_path / "eval"
    run("evaluate", "--train", str(data / "train"), "--val", str(data / "val"), "--out", str(out),
        "--methods", "sterling,random", "--epochs", "8", "--batch-size", "32", "--no-tsne")
    rows = {r.split(",")[0]: r.split(",") for r in (out / "evaluate.csv").read_text().splitlines()[1:]}
    acc = float(rows["STERLING (vi+mm)"][1])
    assert acc > 0.6, acc  # 3 terrains: chance is about 0.33
    assert (out / "evaluate.md").read_text().count("|") > 10


def _costs_of_patches(source, chw, robot=None):
    """The costs a CostSource's costmap (the nodelet's model::Costmapper) gives `chw` (uint8 RGB
    [N, 3, px, px]) laid out in the first N cells of a BEV of `robot` (spot by default), the rest
    unseen: the patches it tiles are these patches, one per cell."""
    from sterling.robot import load_robot

    tiler = source.bind(robot or load_robot("spot"))
    n, px = len(chw), chw.shape[-1]
    assert not tiler.dense and n <= tiler.rows * tiler.cols
    bev = np.zeros((tiler.rows * px, tiler.cols * px, 3), np.uint8)
    valid = np.zeros(bev.shape[:2], np.uint8)
    for k in range(n):
        r, c = divmod(k, tiler.cols)
        bev[r * px:(r + 1) * px, c * px:(c + 1) * px] = chw[k].transpose(1, 2, 0)[..., ::-1]  # RGB -> BGR
        valid[r * px:(r + 1) * px, c * px:(c + 1) * px] = 255
    patches, cells = tiler.tile(bev, valid, True)
    assert cells.tolist() == list(range(n)) and np.array_equal(patches, chw)
    return np.asarray(source.costmap(bev, valid, None, (0.0, 0.0, 0.0)).cost).ravel()[:n]


def test_cluster_rank_utility_export_and_cpp_load(data, tmp_path, caplog):
    run_dir = tmp_path / "run"
    run("train", str(data / "train"), "--out", str(run_dir), "--epochs", "4", "--batch-size", "32")
    model = str(run_dir / "model.pt")
    run("cluster", "--model", model, "--data", str(data / "train"), "--out", str(tmp_path / "cl"), "--k-max", "6")
    import yaml

    cl = yaml.safe_load((tmp_path / "cl" / "clusters.yaml").read_text())
    assert 2 <= cl["k"] <= 6 and (tmp_path / "cl" / "cluster_0.png").exists()
    k = cl["k"]
    bad = run("rank", "--clusters", str(tmp_path / "cl"), "--order", "0>0", check=False)
    assert bad.returncode == 2 and "appears twice" in bad.stderr
    run("rank", "--clusters", str(tmp_path / "cl"), "--order-terrains", PREF)
    prefs = yaml.safe_load((tmp_path / "cl" / "preferences.yaml").read_text())
    assert sorted(c for t in prefs["tiers"] for c in t) == list(range(k))
    p = run("fit-utility", "--model", model, "--clusters", str(tmp_path / "cl"), "--preferences",
            str(tmp_path / "cl" / "preferences.yaml"), "--data", str(data / "train"), "--val", str(data / "val"),
            "--out", str(tmp_path / "u.pt"))
    agreement = float([l for l in p.stdout.splitlines() if l.startswith("heldout_agreement_true_terrain")][0].split()[-1])
    assert agreement > 0.7, p.stdout
    run("export", "--model", model, "--utility", str(tmp_path / "u.pt"), "--data", str(data / "val"),
        "--out", str(tmp_path / "sterling.pt"))
    from sterling.export import load_exported

    m, meta = load_exported(str(tmp_path / "sterling.pt"))
    assert meta["patch_px"] == 64 and meta["patch_m"] == 0.5 and meta["px_per_m"] == 128.0
    assert meta["preference_order"] == prefs["order"]
    val = Dataset.load([str(data / "val")])
    x = torch.from_numpy(np.ascontiguousarray(val.first_patch(np.arange(12)))).permute(0, 3, 1, 2).contiguous()
    with torch.no_grad():
        costs = m(x).numpy()
        emb = m.embed(x).numpy()
    assert costs.shape == (12,) and ((costs >= 0) & (costs <= 1)).all()
    np.testing.assert_allclose(np.linalg.norm(emb, axis=1), 1.0, rtol=1e-5)
    # The same model through libtorch in C++ (the costmap nodelet's loader).
    x.numpy().tofile(tmp_path / "p.bin")
    out = subprocess.run(["rosrun", "sterling", "model_check", str(tmp_path / "sterling.pt"), str(tmp_path / "p.bin")],
                         capture_output=True, text=True, check=True).stdout
    cpp = np.array([float(l.split()[1]) for l in out.splitlines() if l.startswith("cost ")])
    np.testing.assert_allclose(cpp, costs, atol=1e-5)
    # The dense mode: on one patch it is forward(); on a larger image, one cost per 64 px square every
    # 16 px, the same in libtorch as in torch.
    assert meta["dense_stride_px"] == 16 and "dense_stride_px 16" in out
    with torch.no_grad():
        np.testing.assert_allclose(m.dense(x[:1]).numpy().ravel(), costs[:1], atol=1e-5)
        image = torch.from_numpy(np.random.default_rng(0).integers(0, 256, (1, 3, 128, 192), dtype=np.uint8))
        dense = m.dense(image).numpy()
    assert dense.shape == (1, 5, 9) and ((dense >= 0) & (dense <= 1)).all()
    image.numpy().tofile(tmp_path / "img.bin")
    out = subprocess.run(["rosrun", "sterling", "model_check", str(tmp_path / "sterling.pt"), "--dense", "128", "192",
                          str(tmp_path / "img.bin")], capture_output=True, text=True, check=True).stdout
    cpp = {(int(l.split()[1]), int(l.split()[2])): float(l.split()[3]) for l in out.splitlines() if l.startswith("dense ")}
    assert sorted(cpp) == [(r, c) for r in range(5) for c in range(9)]
    np.testing.assert_allclose([cpp[r, c] for r in range(5) for c in range(9)], dense.ravel(), atol=1e-5)
    # Dense against per-patch costs of the same squares on real (rendered) BEVs. The zero-padding
    # difference depends on the model: the 20-epoch STERLING models of Table 1 give mean 0.04, p99 0.35
    # (README "Dense costmap"); this 4-epoch model on the small test world gave mean 0.22, p99 0.56
    # (seed 0, 3 frames), whence the bounds; the terrains keep their order.
    from sterling.bench.dense import dense_agreement
    from sterling.robot import load_robot
    from sterling.sim.world import World

    agree = dense_agreement(m, meta, load_robot("spot"), World("test_small"), frames=3, seed=0)
    print("dense agreement", agree["all"], agree["neighbour_mean"], agree["terrain_order_dense"])
    assert agree["all"]["squares"] > 500
    assert agree["all"]["mean"] <= 0.3 and agree["all"]["p99"] <= 0.7, agree["all"]
    assert agree["terrain_order_dense"] == agree["terrain_order_per_patch"], agree["per_terrain"]
    # The export carries its clusters: a new order applied at runtime (the costmap nodelet's
    # ~set_preference_order, here through the benchmark's CostSource and the same core code) gives
    # the costs of the tier ablation's export for that order, without retraining.
    assert len(meta["clusters"]["centers"]) == k and len(meta["clusters"]["centers"][0]) == 64
    assert sorted(set(meta["clusters"]["terrains"])) <= sorted(PREF.replace(">", "=").split("="))
    from sterling.bench.trial import CostSource
    from sterling.pipeline import export_tiers

    export_tiers(model, str(tmp_path / "cl"), str(tmp_path / "cl" / "preferences.yaml"), [str(data / "val")],
                 str(tmp_path / "tiers.pt"))
    runtime = CostSource("sterling-runtime", str(tmp_path / "sterling.pt"), preference_order=prefs["order"])
    tiers = CostSource("sterling-tiers", str(tmp_path / "tiers.pt"))
    chw = x.numpy()
    np.testing.assert_array_equal(_costs_of_patches(runtime, chw), _costs_of_patches(tiers, chw))
    reversed_order = ">".join(reversed(prefs["order"].split(">")))
    flipped = CostSource("sterling-runtime", str(tmp_path / "sterling.pt"), preference_order=reversed_order)
    np.testing.assert_allclose(_costs_of_patches(flipped, chw), 1 - _costs_of_patches(tiers, chw),
                               atol=1e-6)
    # Novelty: the export carries a bank of training features and a threshold calibrated on patches
    # outside it; the C++ loader reads both. Sand, in no training world, scores higher than each
    # known terrain seen the same way (BEV squares rendered in test_sand: the training world with a
    # block of sand), and CostSource (the benchmark's, through the nodelet's model::Costmapper and
    # its core::NoveltyDetector) costs novel squares at novel_cost.
    nov = meta["novelty"]
    assert nov["k"] == 5 and nov["threshold"] > 0 and nov["quantile"] == 0.99 and not nov["held_out"]
    bank = m.novelty_bank_features().numpy()
    assert bank.shape[1] == 64 and bank.shape[0] == nov["bank_size"] > nov["k"]
    assert f"novelty_bank {bank.shape[0]}" in out and "novelty_k 5" in out
    from sterling.bench.novelty import novelty_by_terrain

    scores = novelty_by_terrain(m, meta, load_robot("spot"), World("test_sand"), frames=12, seed=0)["per_terrain"]
    print("novelty by terrain", scores)
    assert {"sand", "grass", "cement_sidewalk", "bush"} <= set(scores)
    for known in ("grass", "cement_sidewalk", "bush"):
        assert scores["sand"]["mean_score"] > scores[known]["mean_score"], scores
    novel = CostSource("sterling", str(tmp_path / "sterling.pt"), novelty=core.NoveltyParams(True, 0.7))
    plain = CostSource("sterling", str(tmp_path / "sterling.pt"), novelty=core.NoveltyParams(False, 0.7))
    far = np.full((4, 3, 64, 64), 255, np.uint8)
    far[:, 1:] = 0  # saturated red: far from every bank feature of sidewalk, grass and bush
    chw2 = np.concatenate([chw, far])
    c_novel, c_plain = _costs_of_patches(novel, chw2), _costs_of_patches(plain, chw2)
    with torch.no_grad():
        s = core.NoveltyDetector(bank, nov["k"], nov["threshold"]).scores(m.embed(torch.from_numpy(chw2)).numpy())
    np.testing.assert_allclose(c_novel, np.where(s > 1, 0.7, c_plain), atol=1e-6)
    assert novel.last_frame.novel == novel.novel_cells == int((s > 1).sum()) > 0 and plain.last_frame.novel == 0
    assert novel.scores_novelty and not plain.scores_novelty
    # Table 1's trials and the hike build their sources through one function: sterling-novelty is
    # STERLING's export with novelty on at the robot YAML's novel_cost (config/spot.yaml ships it
    # off, so plain sterling scores none), sterling-runtime applies the order it is given.
    from sterling.bench.trial import method_cost_source, novelty_params

    spot = load_robot("spot")
    assert not novelty_params(spot).enabled
    by_method = {mth: method_cost_source(mth, spot, str(tmp_path / "sterling.pt"), order=reversed_order)
                 for mth in ("sterling", "sterling-novelty", "sterling-runtime")}
    for src in by_method.values():
        src.bind(spot)
    assert not by_method["sterling"].scores_novelty and not by_method["sterling-runtime"].scores_novelty
    assert by_method["sterling-novelty"].scores_novelty
    assert by_method["sterling-novelty"].novelty.enabled
    assert by_method["sterling-novelty"].novelty.novel_cost == novelty_params(spot).novel_cost
    by_costs = {mth: _costs_of_patches(src, chw2) for mth, src in by_method.items()}
    np.testing.assert_allclose(by_costs["sterling-novelty"],
                               np.where(s > 1, novelty_params(spot).novel_cost, by_costs["sterling"]), atol=1e-6)
    np.testing.assert_array_equal(by_costs["sterling-runtime"], _costs_of_patches(flipped, chw2))
    # The robot YAML's costmap.preference_order applies as the nodelet applies ~costmap/preference_order;
    # one the clusters refuse leaves the model's own costs, with an error naming it (the nodelet's fallback).
    import logging

    import yaml

    for name, order in (("reranked", reversed_order), ("typo", "0>0")):
        cfg = yaml.safe_load(open(spot.path))
        cfg["costmap"]["preference_order"] = order
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(cfg))
    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="sterling.bench"):
        reranked = _costs_of_patches(CostSource("sterling", str(tmp_path / "sterling.pt")), chw2,
                                     load_robot(str(tmp_path / "reranked.yaml")))
        assert not caplog.text
        typo = _costs_of_patches(CostSource("sterling", str(tmp_path / "sterling.pt")), chw2,
                                 load_robot(str(tmp_path / "typo.yaml")))
    np.testing.assert_array_equal(reranked, by_costs["sterling-runtime"])
    np.testing.assert_array_equal(typo, by_costs["sterling"])
    assert "costmap.preference_order '0>0' not applied" in caplog.text and "typo.yaml" in caplog.text
    with pytest.raises(ValueError, match="supervised: no exported model"):
        method_cost_source("supervised", spot)
    # A file that is not a model is refused with its name.
    (tmp_path / "junk.pt").write_bytes(b"not a model")
    p = subprocess.run(["rosrun", "sterling", "model_check", str(tmp_path / "junk.pt")], capture_output=True, text=True)
    assert p.returncode == 1 and str(tmp_path / "junk.pt") in p.stderr


def test_baselines_export_in_the_same_contract(data, tmp_path):
    # ganav: the GA-Nav-like baseline (fully-supervised, trained on another domain's shards in the
    # benchmark); here on the test shards, to check that it exports and loads in C++ under its name
    for method in ("supervised", "rca", "ganav"):
        out = tmp_path / f"{method}.pt"
        run("train-cost", str(data / "train"), "--method", method, "--order-terrains", PREF, "--epochs", "2", "--out", str(out))
        o = subprocess.run(["rosrun", "sterling", "model_check", str(out)], capture_output=True, text=True, check=True).stdout
        assert f"method {method}" in o
        if method == "ganav":
            assert f"order {PREF}" in o


def test_supervised_baseline_keeps_the_epoch_of_lowest_held_out_error(data, tmp_path):
    """train-cost --val: the exported model is the epoch with the lowest held-out MSE (not the last),
    and the held-out costs per preference tier are reported in the log and the metadata."""
    import re

    out = tmp_path / "supervised.pt"
    p = subprocess.run([PY, "-m", "sterling", "train-cost", str(data / "train"), "--val", str(data / "val"),
                        "--method", "supervised", "--order-terrains", PREF, "--epochs", "3", "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-3000:]
    val = [float(v) for v in re.findall(r"val_mse ([0-9.]+)", p.stderr)]
    assert len(val) == 3, p.stderr[-3000:]
    extra = {"metadata.json": ""}
    torch.jit.load(str(out), _extra_files=extra)
    held = json.loads(extra["metadata.json"])["held_out"]
    assert held["epoch_kept"] == int(np.argmin(val)) + 1
    assert held["val_mse"] == pytest.approx(min(val), abs=1e-4)
    assert held["tiers"] and all(line.startswith("tier ") for line in held["tiers"])
    assert "held-out tier 0" in p.stderr


def test_ranking_page_in_headless_chromium(data, tmp_path):
    pytest.importorskip("selenium")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select

    from sterling.rank import serve
    import yaml

    # A clusters file with three clusters and their grid images (as `cluster` writes them).
    from sterling.cluster import make_grid, write_png

    folder = tmp_path / "cl"
    folder.mkdir()
    ds = Dataset.load([str(data / "val")])
    clusters = []
    for c in range(3):
        write_png(str(folder / f"cluster_{c}.png"), make_grid(ds.first_patch(np.arange(c * 4, c * 4 + 4)), cols=4))
        clusters.append({"id": c, "size": 4, "image": f"cluster_{c}.png", "examples": []})
    (folder / "clusters.yaml").write_text(yaml.safe_dump({"k": 3, "centers": [[0.0]] * 3, "clusters": clusters}))
    from sterling.cluster import load_clusters

    cl = load_clusters(str(folder))
    url = {}
    ready = threading.Event()
    result = {}
    t = threading.Thread(target=lambda: result.update(serve(cl, str(folder / "prefs.yaml"), 0,
                                                            ready=lambda u: (url.update(u=u), ready.set()))), daemon=True)
    t.start()
    assert ready.wait(10)
    assert url["u"].startswith("http://127.0.0.1:")
    opts = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        opts.add_argument(a)
    opts.binary_location = "/usr/bin/chromium"
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        driver.get(url["u"])
        assert len(driver.find_elements(By.TAG_NAME, "img")) == 3
        Select(driver.find_element(By.ID, "tier_0")).select_by_value("2")  # cluster 0: second tier
        Select(driver.find_element(By.ID, "tier_1")).select_by_value("1")  # cluster 1: most preferred
        Select(driver.find_element(By.ID, "tier_2")).select_by_value("2")  # cluster 2: tied with 0
        driver.find_element(By.ID, "save").click()
        t.join(15)
        assert not t.is_alive(), "the page did not save"
    finally:
        driver.quit()
    saved = yaml.safe_load((folder / "prefs.yaml").read_text())
    assert saved["order"] == "1>0=2" and saved["source"] == "web"
    assert result["order"] == "1>0=2"


def test_ser_embedding_is_learned_from_time_alone_and_groups_near_samples(data):
    """SE-R's IPT embedding (Zurn et al.'s recipe): trained without labels, samples a second apart end
    up closer than random pairs, and its k-means pseudo-labels agree with the terrains above chance."""
    from sklearn.metrics import adjusted_rand_score
    from sterling.ser import ser_ipt_embedding, ser_pseudo_labels
    from sterling.train import TrainConfig

    ds = Dataset.load(sorted(str(p) for p in (data / "train").glob("*.shard")))
    stats = ds.ipt_stats()
    x = normalise_ipt(ds.psd, stats)
    dims = {k: int(np.prod(ds.psd[k].shape[1:])) for k in ds.streams}
    torch.manual_seed(0)
    z = ser_ipt_embedding(ds, x, dims, TrainConfig(seed=0), torch.device("cpu"), epochs=15, batch=64)
    assert z.shape == (len(ds), 64) and np.allclose(np.linalg.norm(z, axis=1), 1, atol=1e-4)
    near = np.linalg.norm(z[1:] - z[:-1], axis=1)[np.diff(np.repeat(np.arange(len(ds.sizes)), ds.sizes)) == 0]
    rng = np.random.default_rng(0)
    far = np.linalg.norm(z[rng.integers(0, len(z), 2000)] - z[rng.integers(0, len(z), 2000)], axis=1)
    assert near.mean() < 0.5 * far.mean()
    labels, k = ser_pseudo_labels(z, 0, 0)
    assert 2 < k <= 12 and adjusted_rand_score(ds.label, labels) > 0.2  # issue 12: more than 2 clusters


def test_rca_vibration_is_the_1_to_30_hz_power_per_metre_per_second():
    """RCA-like's target as Castro et al.: z-acceleration power in 1-30 Hz divided by speed; power
    outside the band does not count, and samples too slow to vibrate carry no target."""
    from sterling.baselines import RCA_MIN_SPEED, imu_roughness

    psd = np.zeros((4, 101, 3))  # 0..100 Hz in 1 Hz bins at 200 Hz
    psd[0, 10, 2] = 1.0                 # 10 Hz, 1 m/s
    psd[1, 10, 2] = 2.0                 # twice the power at twice the speed: the same roughness
    psd[2, 10, 2], psd[2, 60, 2] = 1.0, 50.0  # plus 60 Hz, outside the band
    psd[3, 10, 2] = 1.0
    psd[:, 10, 0] = 99.0                # other channels do not count
    r = imu_roughness(psd, np.array([1.0, 2.0, 1.0, RCA_MIN_SPEED / 2]), rate=200.0)
    assert r[0] == pytest.approx(0.0, abs=1e-6) and r[1] == pytest.approx(r[0]) and r[2] == pytest.approx(r[0])
    assert np.isnan(r[3])
    # A configured `bins` keeps the lowest bins of the window's axis: 50 bins of a 400-sample window
    # at 200 Hz are 0..24.5 Hz in 0.5 Hz steps (the full spectrum's axis put bin 50 at 102 Hz).
    short = np.zeros((1, 50, 3))
    short[0, 40, 2] = 1.0  # 20 Hz: in the band
    assert imu_roughness(short, np.array([1.0]), rate=200.0, window_length=400)[0] == pytest.approx(0.0, abs=1e-6)
    assert imu_roughness(short, np.array([1.0]), rate=200.0)[0] < -8  # the old axis: 81.6 Hz, outside


def test_two_ranks_under_torchrun_follow_the_loss_curve_of_one_process(data, tmp_path):
    """`train` under torchrun (2 ranks, gloo, each reading its share of the shards, the loss on the
    all-gathered global batch, DDP's averaged gradients): the same global batch gives one process's
    loss curve within 2 % per epoch (measured: 0.4-0.9 %; the ranks draw their own patches and
    augmentations, and BatchNorm uses each rank's statistics on CPU). Only rank 0 writes the run."""
    import csv
    import socket

    common = [str(data / "train"), "--epochs", "3", "--batch-size", "32", "--threads", "1"]
    run("train", *common, "--out", str(tmp_path / "one"))
    def torchrun(*args):
        with socket.socket() as s:  # a free rendezvous port (not torchrun's fixed 29400: tests run side by side)
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        return subprocess.run([PY, "-m", "sterling.torchrun", "--nnodes", "1", "--nproc_per_node", "2", "--rdzv_backend",
                               "c10d", "--rdzv_endpoint", f"127.0.0.1:{port}", "-m", "sterling", "train", *common, *args],
                              capture_output=True, text=True, timeout=600)

    p = torchrun("--out", str(tmp_path / "two"))
    assert p.returncode == 0, p.stderr[-3000:]
    assert "rank 1 of 2, gloo" in p.stderr and "rank 0 of 2, gloo" in p.stderr

    def curve(run_dir):
        with open(run_dir / "losses.csv") as f:
            return [float(r["loss"]) for r in csv.DictReader(f)]

    one, two = curve(tmp_path / "one"), curve(tmp_path / "two")
    assert len(one) == len(two) == 3 and two[-1] < two[0], (one, two)
    for a, b in zip(one, two):
        assert abs(a - b) <= 0.02 * a, (one, two)
    from sterling.train import load_model

    model, info = load_model(str(tmp_path / "two" / "model.pt"))
    assert len(info["history"]) == 3
    # A method that needs all the data in one process is refused with the reason.
    p = torchrun("--method", "ser", "--out", str(tmp_path / "ser"))
    assert p.returncode != 0 and "does not run under torchrun" in p.stderr
    assert not (tmp_path / "ser").exists()


def test_evaluate_summarises_seeds_with_mean_spread_and_ranks():
    from sterling.evaluate import summarize

    def rows(a, b):
        return [{"method": "A", "accuracy": a, "accuracy_leaf_covered": 0.5, "accuracy_grass_bush": a, "epochs": 3},
                {"method": "B", "accuracy": b, "accuracy_leaf_covered": 0.2, "accuracy_grass_bush": b, "epochs": 3}]

    out = summarize({0: rows(0.8, 0.6), 1: rows(0.6, 0.7), 2: rows(0.7, 0.5)})
    a, b = out
    assert a["accuracy_mean"] == pytest.approx(0.7) and a["accuracy_sd"] == pytest.approx(0.1)
    assert (a["accuracy_min"], a["accuracy_max"]) == (0.6, 0.8)
    assert a["rank_per_seed"] == "1 2 1" and b["rank_per_seed"] == "2 1 2"
    assert (a["rank_of_mean"], b["rank_of_mean"]) == (1, 2)
    assert b["accuracy_leaf_covered_sd"] == pytest.approx(0.0) and a["seeds"] == 3
    # methods are paired by name, whatever their order in each seed; one seed has no spread
    swapped = summarize({0: rows(0.8, 0.6), 1: rows(0.6, 0.7)[::-1]})
    assert swapped[0]["accuracy_per_seed"] == "0.800 0.600" and swapped[1]["accuracy_per_seed"] == "0.600 0.700"
    one = summarize({0: rows(0.8, 0.6)})
    assert one[0]["accuracy_sd"] != one[0]["accuracy_sd"]  # NaN: printed n/a


def test_evaluate_over_seeds_writes_each_seed_and_the_summary(data, tmp_path):
    out = tmp_path / "eval_seeds"
    run("evaluate", "--train", str(data / "train"), "--val", str(data / "val"), "--out", str(out),
        "--methods", "random", "--seeds", "0,1", "--no-tsne")
    assert (out / "seed0" / "evaluate.csv").exists() and (out / "seed1" / "evaluate.csv").exists()
    md = (out / "evaluate.md").read_text()
    assert "training seeds 0, 1" in md and "random init" in md and "+-" in md
    p = run("evaluate", "--train", str(data / "train"), "--val", str(data / "val"), "--out", str(tmp_path / "x"),
            "--methods", "random", "--seeds", "0,0", check=False)
    assert p.returncode != 0 and "distinct seeds" in p.stderr
