"""Install space: `make install` gives a package that works without the source tree or devel space.

The fixture installs the package with `DESTDIR=<tmp> cmake --install BUILD` and every test runs its
command in a fresh environment that sources only `<tmp>/<prefix>/setup.bash` (no devel space, no
PYTHONPATH into the source tree, working directory outside it). BUILD is the repository's `_build/`
when scripts/setup.sh configured it (an incremental build, normally nothing to compile); otherwise
a build tree of its own under the system temp dir, configured like scripts/setup.sh does (a full
build the first time, reused afterwards).

DESTDIR rather than `cmake --install BUILD --prefix DIR`: catkin writes the prefix configured at
cmake time into its install rules for setup.bash/_setup_util.py and for the Python package (its
setup.py install), so --prefix would split the install in two. DESTDIR moves all of it; catkin's
setup.bash locates itself, so the staged copy is usable where it lies.
"""
import hashlib
import os
import shutil
import subprocess
import tempfile

import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
PY = "/usr/bin/python3"
CMAKE = shutil.which("cmake", path="/usr/bin:/bin:" + os.environ.get("PATH", ""))
JOBS = os.environ.get("STERLING_JOBS") or str(os.cpu_count() or 1)

pytestmark = pytest.mark.skipif(CMAKE is None, reason="cmake not found: cannot build the install space")


def _cache(build):
    """CMakeCache.txt of `build` as {name: value} ({} when it is not configured)."""
    path = os.path.join(build, "CMakeCache.txt")
    if not os.path.isfile(path):
        return {}
    out = {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if "=" in line and not line.startswith(("#", "//")):
                key, value = line.rstrip("\n").split("=", 1)
                out[key.split(":", 1)[0]] = value
    return out


def _configured_here(build):
    home = _cache(build).get("CMAKE_HOME_DIRECTORY")
    return home is not None and os.path.realpath(home) == os.path.realpath(ROOT)


def _run(cmd, what, timeout, env=None):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    assert p.returncode == 0, f"{what} failed ({p.returncode}):\n{p.stdout[-4000:]}\n{p.stderr[-4000:]}"
    return p


def _build_tree():
    """A configured, up-to-date build tree of this source tree: _build/ if there is one, else our own."""
    env = dict(os.environ, PATH="/usr/bin:/bin:" + os.environ.get("PATH", ""))
    build = os.path.join(ROOT, "_build")
    if not _configured_here(build):
        key = hashlib.sha1(os.path.realpath(ROOT).encode()).hexdigest()[:10]
        build = os.path.join(tempfile.gettempdir(), f"sterling-install-test-{key}")
        if not _configured_here(build):
            shutil.rmtree(build, ignore_errors=True)
            _run([CMAKE, "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
                  f"-DCATKIN_DEVEL_PREFIX={build}/devel", f"-DCMAKE_INSTALL_PREFIX={build}/install",
                  "-DPYTHON_EXECUTABLE=/usr/bin/python3", "-DPython3_EXECUTABLE=/usr/bin/python3",
                  "-DCATKIN_ENABLE_TESTING=OFF"], "cmake configure", 600, env)
            open(os.path.join(build, "CATKIN_IGNORE"), "w").close()
    _run([CMAKE, "--build", build, "-j", JOBS], f"cmake --build {build}", 3600, env)
    return build


@pytest.fixture(scope="module")
def install(tmp_path_factory):
    """(prefix, run): the staged install space and a runner of commands in it alone."""
    build = _build_tree()
    stage = str(tmp_path_factory.mktemp("stage"))
    _run([CMAKE, "--install", build], "cmake --install", 600, dict(os.environ, DESTDIR=stage))
    prefix = stage + _cache(build)["CMAKE_INSTALL_PREFIX"]
    assert os.path.isfile(os.path.join(prefix, "setup.bash"))
    work = str(tmp_path_factory.mktemp("work"))  # cwd: `python3 -m` puts it first on sys.path
    clean = {"HOME": os.environ.get("HOME", work), "PATH": "/usr/bin:/bin", "LANG": "C.UTF-8",
             "ROS_IP": "127.0.0.1", "ROS_HOSTNAME": "127.0.0.1", "ROS_HOME": os.path.join(work, "ros_home"),
             "PYTHONDONTWRITEBYTECODE": "1"}

    def run(*cmd, timeout=120):
        # setup.bash reads the positional arguments (--extend, --local): none of ours may reach it.
        script = f'cmd=("$@"); set --; source "{prefix}/setup.bash" && exec "${{cmd[@]}}"'
        return subprocess.run(["bash", "-c", script, "bash", *cmd], capture_output=True, text=True,
                              timeout=timeout, env=clean, cwd=work)

    return prefix, run


def test_environment_points_into_the_install_space_only(install):
    prefix, run = install
    p = run("env")
    assert p.returncode == 0, p.stderr
    env = dict(line.split("=", 1) for line in p.stdout.splitlines() if "=" in line)
    for var in ("PYTHONPATH", "ROS_PACKAGE_PATH", "LD_LIBRARY_PATH", "CMAKE_PREFIX_PATH"):
        assert prefix in env.get(var, ""), (var, env.get(var))
        assert ROOT not in env.get(var, "").replace(prefix, ""), (var, env[var])
    p = run("rospack", "find", "sterling")
    assert p.returncode == 0 and p.stdout.strip() == os.path.join(prefix, "share", "sterling"), p


def test_python_package_and_subpackages_import_from_the_install_space(install):
    prefix, run = install
    code = ("import sterling, sterling.sim, sterling.data, sterling._core, sterling._model, sterling.msg, sterling.cfg\n"
            "import sterling.sim.simulator, sterling.data.extract, sterling.cli\n"
            "from sterling.config import CONFIG_DIR\n"
            "for m in (sterling, sterling.sim, sterling.data, sterling._core, sterling._model, sterling.msg): print(m.__file__)\n"
            "print(CONFIG_DIR)")
    p = run(PY, "-c", code)
    assert p.returncode == 0, p.stderr
    *files, config_dir = p.stdout.split()
    assert all(f.startswith(prefix + os.sep) for f in files), files
    assert config_dir == os.path.join(prefix, "share", "sterling", "config")
    for name in ("spot.yaml", "jackal.yaml", "terrains.yaml", "training.yaml", "worlds/campus.yaml"):
        assert os.path.isfile(os.path.join(config_dir, name)), name


def test_cli_runs_and_simulates_with_the_installed_worlds_and_robots(install):
    prefix, run = install
    p = run(PY, "-m", "sterling", "--help")
    assert p.returncode == 0 and "usage: python3 -m sterling" in p.stdout, p.stderr
    out = os.path.join(os.path.dirname(prefix), "small.bag")
    p = run(PY, "-m", "sterling", "simulate", "--world", "test_small", "--robot", "jackal", "--minutes", "0.02",
            "--out", out)
    assert p.returncode == 0, p.stderr
    world = os.path.join(prefix, "share", "sterling", "config", "worlds", "test_small.yaml")
    assert f"world test_small ({world}), robot jackal" in p.stderr
    assert os.path.getsize(out) > 0
    p = run(PY, "-m", "sterling", "simulate", "--world", "no_such_world", "--minutes", "0.02", "--out", out + "2")
    assert p.returncode != 0
    assert os.path.join(prefix, "share", "sterling", "config", "worlds", "no_such_world.yaml") in p.stderr


def test_rosrun_finds_the_installed_executables(install):
    prefix, run = install
    p = run("rosrun", "sterling", "model_check")
    assert p.returncode == 2 and "usage: model_check MODEL.pt" in p.stderr, p
    missing = os.path.join(prefix, "missing.pt")
    p = run("rosrun", "sterling", "model_check", missing)
    assert p.returncode == 1 and f"{missing}: cannot load" in p.stderr, p
    p = run("rosrun", "sterling", "bag_check")
    assert p.returncode != 0 and "usage" in p.stderr.lower(), p
    assert os.access(os.path.join(prefix, "lib", "sterling", "sim_node"), os.X_OK)
    p = run("rospack", "plugins", "--attrib=plugin", "nodelet")
    assert f"sterling {prefix}/share/sterling/nodelets.xml" in p.stdout, p


def test_roslaunch_resolves_the_installed_launch_files_and_parameters(install):
    prefix, run = install
    share = os.path.join(prefix, "share", "sterling")
    p = run("roslaunch", "--files", "sterling", "sim.launch")
    assert p.returncode == 0, p.stderr
    assert set(p.stdout.split()) == {os.path.join(share, "launch", n) for n in ("sim.launch", "sterling.launch")}
    p = run("roslaunch", "--nodes", "sterling", "sim.launch")
    assert p.returncode == 0, p.stderr
    assert set(p.stdout.split()) == {"/sim", "/sterling_manager", "/bev", "/costmap", "/ipt", "/planner"}
    p = run("roslaunch", "--dump-params", "sterling", "sim.launch", "robot:=jackal")  # loads config/jackal.yaml
    assert p.returncode == 0, p.stderr
    assert "/bev/camera/fx:" in p.stdout and "/planner/" in p.stdout and "/sim/world: campus" in p.stdout
