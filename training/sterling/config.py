"""YAML configuration loading with errors that name the file, the key and the problem."""
import os

import yaml


def _find_config_dir():
    """The package's shared config folder (worlds, robots, terrains, training options).

    Source tree (and devel space, which runs this file from the source tree): <repo>/config, next to
    training/. Install space (`make install`): <prefix>/share/sterling/config, this file being
    <prefix>/lib/python3/dist-packages/sterling/config.py. Else wherever ROS finds the package
    (rospkg); else the source-tree path, so that errors name the file looked for.
    """
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.normpath(os.path.join(here, "..", ".."))
    source = os.path.join(root, "config")
    if os.path.isdir(source) and os.path.isfile(os.path.join(root, "package.xml")):
        return source
    up = here
    for _ in range(5):  # <prefix>/lib/python3/dist-packages/sterling (or lib/python3.X/site-packages/sterling)
        up = os.path.dirname(up)
        installed = os.path.join(up, "share", "sterling", "config")
        if os.path.isdir(installed):
            return installed
    try:
        import rospkg

        found = os.path.join(rospkg.RosPack().get_path("sterling"), "config")
        if os.path.isdir(found):
            return found
    except Exception:  # rospkg missing, or the package is not on ROS_PACKAGE_PATH
        pass
    return source


CONFIG_DIR = _find_config_dir()


class ConfigError(ValueError):
    """A configuration file is missing, unreadable or has a wrong value.

    The message always has the form ``<file>: <key>: <problem>``.
    """

    def __init__(self, path, key, problem):
        self.path, self.key, self.problem = path, key, problem
        super().__init__(f"{path}: {key or '<top level>'}: {problem}")

    def __reduce__(self):
        # Picklable with its three fields: a worker process's error must reach the parent (a pool
        # whose result cannot be unpickled hangs).
        return type(self), (self.path, self.key, self.problem)


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the last one
    silently: a pasted block would override an earlier value without a word)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # `<<: *anchor` is expanded by the base class
                continue
            if isinstance(key_node, yaml.ScalarNode):
                key = self.construct_object(key_node, deep=True)
                if isinstance(key, (str, int, float, bool)) and key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key!r} given twice in one mapping", key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


def load_yaml(path):
    """Reads a YAML mapping; raises ConfigError for a missing file, a folder, bad YAML or text that
    is not UTF-8, a key given twice, or a non-mapping."""
    if os.path.isdir(path):
        raise ConfigError(path, None, "is a folder, not a YAML file")
    if not os.path.isfile(path):
        raise ConfigError(path, None, "file not found")
    try:
        with open(path, "r", encoding="utf-8") as f:
            data = yaml.load(f, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(path, None, f"invalid YAML{where}: {getattr(exc, 'problem', exc)}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(path, None, f"not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start})") from None
    except OSError as exc:
        raise ConfigError(path, None, f"cannot read: {exc.strerror or exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(path, None, f"expected a mapping, got {type(data).__name__}")
    return data


def resolve_config(name, folder="", suffix=".yaml", relative_to=None):
    """A config given by path, or by name (e.g. 'campus' -> config/worlds/campus.yaml).

    A name with a path separator or the suffix is a path (relative to `relative_to`, a folder, when
    given: a world's `base:` is found beside the world file). A bare name is looked up beside
    `relative_to` first, then in config/<folder>; a file of that name in the working directory is used
    only when the config folder has none, so that a run's output folder named like a world (e.g.
    `--out test_small`) does not hide the world."""
    if os.path.sep in name or name.endswith(suffix):
        if relative_to is not None and not os.path.isabs(name):
            return os.path.join(relative_to, name)
        return name
    if relative_to is not None:
        beside = os.path.join(relative_to, name + suffix)
        if os.path.isfile(beside):
            return beside
    packaged = os.path.join(CONFIG_DIR, folder, name + suffix)
    if not os.path.isfile(packaged) and os.path.isfile(name):
        return name
    return packaged


def training_section(path, name):
    """(file, a copy of its `name` mapping) of a training YAML; `path` None is config/training.yaml.
    A missing or empty section is {}."""
    path = path or os.path.join(CONFIG_DIR, "training.yaml")
    sec = load_yaml(path).get(name, {}) or {}
    if not isinstance(sec, dict):
        raise ConfigError(path, name, "expected a mapping")
    return path, dict(sec)


def load_section(config, name, build, overrides):
    """(path, build(section)) for the `name` section of the training YAML `config` (None:
    config/training.yaml) with the `overrides` that are not None on top; a bad value (build's
    TypeError or ValueError) is a ConfigError naming the file and the section."""
    path, sec = training_section(config, name)
    sec.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return path, build(sec)
    except (TypeError, ValueError) as exc:
        raise ConfigError(path, name, str(exc)) from None


# Seeds are drawn into numpy's and torch's generators (torch.manual_seed takes at most 64 bits, and
# the training derives per-epoch seeds from it by multiplication): 32 bits, as numpy's legacy seeds.
SEED_BITS = 32  # numpy's and the simulator's seeds are uint32
SEED_MAX = 2**SEED_BITS - 1
SEED_RANGE = f"[0, 2**{SEED_BITS} - 1]"  # SEED_MAX as the error messages write it


def dataclass_from_dict(cls, d, what):
    """cls(**d), refusing keys that are not fields (typos), e.g. what = "train" -> "unknown train option(s)",
    and values of the wrong type (typed_values)."""
    import dataclasses

    known = {f.name for f in dataclasses.fields(cls)}
    unknown = set(d) - known
    if unknown:
        raise ValueError(f"unknown {what} option(s): {', '.join(sorted(unknown))} (known: {', '.join(sorted(known))})")
    return cls(**typed_values(cls, d, what))


def typed_values(cls, d, what):
    """`d`'s values checked against the field types of dataclass `cls` (bool, int, float, str, and
    Optional of these), so that a wrong type is a ValueError naming `what.key` before any work starts
    rather than a TypeError deep inside it. Numbers are coerced where nothing is lost: an int for a
    float field, an integral float (10.0) for an int field, and a string that reads as a number for a
    float field (YAML 1.1, which PyYAML follows, reads 5e-5 without a dot as a string)."""
    import math
    import types
    import typing

    hints = typing.get_type_hints(cls)
    out = dict(d)
    for key, value in d.items():
        kind = hints.get(key)
        args = typing.get_args(kind)
        if typing.get_origin(kind) in (typing.Union, types.UnionType) and type(None) in args:  # Optional, X | None
            if value is None:
                continue
            kind = next(a for a in args if a is not type(None))
        name = f"{what}.{key}"
        if kind is bool:
            if not isinstance(value, bool):
                raise ValueError(f"{name} must be true or false, got {value!r}")
        elif kind is int:
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{name} must be an integer, got {value!r}")
            if (key == "seed" or key.endswith("_seed")) and not 0 <= value <= SEED_MAX:
                raise ValueError(f"{name} must be a seed in {SEED_RANGE}, got {value!r}")
        elif kind is float:
            if isinstance(value, str):
                try:
                    value = float(value)
                except ValueError:
                    raise ValueError(f"{name} must be a number, got {value!r}") from None
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
            value = float(value)
        elif kind is str:
            if not isinstance(value, str):
                raise ValueError(f"{name} must be a string, got {value!r}")
        out[key] = value
    return out


class Section:
    """Typed access to one mapping of a config file, naming `file: a.b.c: problem` on errors."""

    _MISSING = object()

    def __init__(self, data, path, prefix=""):
        if not isinstance(data, dict):
            raise ConfigError(path, prefix or None, f"expected a mapping, got {type(data).__name__}")
        self.data, self.path, self.prefix = data, path, prefix
        self.used = set()

    def key(self, name):
        if self.prefix and name:
            return f"{self.prefix}.{name}"
        return self.prefix or name

    def error(self, name, problem):
        return ConfigError(self.path, self.key(name), problem)

    def has(self, name):
        return name in self.data

    def raw(self, name, default=_MISSING):
        self.used.add(name)
        if name not in self.data:
            if default is Section._MISSING:
                raise self.error(name, "missing (required)")
            return default
        return self.data[name]

    def number(self, name, default=_MISSING, lo=None, hi=None, integer=False):
        v = self.raw(name, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.error(name, f"expected a number, got {v!r}")
        if v != v or v in (float("inf"), float("-inf")):  # before int(): int(inf) raises, int(nan) too
            raise self.error(name, f"must be finite, got {v!r}")
        if integer and int(v) != v:
            raise self.error(name, f"expected an integer, got {v!r}")
        v = int(v) if integer else float(v)
        if lo is not None and v < lo:
            raise self.error(name, f"must be >= {lo}, got {v}")
        if hi is not None and v > hi:
            raise self.error(name, f"must be <= {hi}, got {v}")
        return v

    def string(self, name, default=_MISSING, choices=None):
        v = self.raw(name, default)
        if not isinstance(v, str):
            raise self.error(name, f"expected a string, got {v!r}")
        if choices is not None and v not in choices:
            raise self.error(name, f"must be one of {sorted(choices)}, got {v!r}")
        return v

    def boolean(self, name, default=_MISSING):
        v = self.raw(name, default)
        if not isinstance(v, bool):
            raise self.error(name, f"expected true or false, got {v!r}")
        return v

    def vector(self, name, length=None, default=_MISSING, lo=None, hi=None):
        v = self.raw(name, default)
        if not isinstance(v, (list, tuple)) or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in v
        ):
            raise self.error(name, f"expected a list of numbers, got {v!r}")
        if length is not None and len(v) != length:
            raise self.error(name, f"expected {length} numbers, got {len(v)}")
        for x in v:
            if x != x or abs(x) == float("inf"):
                raise self.error(name, f"must be finite, got {v!r}")
            if (lo is not None and x < lo) or (hi is not None and x > hi):
                raise self.error(name, f"values must be in [{lo}, {hi}], got {v!r}")
        return [float(x) for x in v]

    def section(self, name, default=_MISSING):
        v = self.raw(name, default)
        return Section(v if v is not None else {}, self.path, self.key(name))

    def list(self, name, default=_MISSING):
        v = self.raw(name, default)
        if not isinstance(v, list):
            raise self.error(name, f"expected a list, got {type(v).__name__}")
        return v

    def reject_unknown(self):
        """Unknown keys are typos more often than not: refuse them."""
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            raise self.error(unknown[0], f"unknown key (known: {', '.join(sorted(self.used))})")
