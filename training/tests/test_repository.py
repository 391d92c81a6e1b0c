"""The repository as a newcomer meets it: the README's first commands exist and are executable."""
import os
import re
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def first_code_block():
    text = open(os.path.join(ROOT, "README.md")).read()
    m = re.search(r"```(?:bash|sh)?\n(.*?)```", text, re.S)
    assert m, "README.md has no code block"
    return m.group(1)


def test_readme_starts_with_the_two_commands_and_both_are_executable():
    block = first_code_block()
    commands = [line.split()[0] for line in block.splitlines() if line.strip() and not line.startswith("#")]
    assert commands[:2] == ["scripts/demo.sh", "scripts/test.sh"], commands
    for c in commands[:2]:
        path = os.path.join(ROOT, c)
        assert os.path.isfile(path), c
        assert os.access(path, os.X_OK), f"{c} is not executable"
        with open(path) as f:
            assert f.readline().startswith("#!"), f"{c} has no shebang"
    # The bit must be in git too, or a fresh clone gets "Permission denied".
    if os.path.isdir(os.path.join(ROOT, ".git")):
        out = subprocess.run(["git", "-C", ROOT, "ls-files", "-s", *commands[:2], ".ci/run"], capture_output=True,
                             text=True).stdout.split("\n")
        modes = {line.split("\t")[1]: line.split()[0] for line in out if line.strip()}
        for c in [*commands[:2], ".ci/run"]:
            assert modes.get(c) == "100755", f"{c} is committed without its executable bit ({modes.get(c)})"
