"""Every parameter is documented in the README with its type, default and unit (the project rule).

Static: it reads the C++ sources, the YAML files and README.md; no roscore, no build.

Where the names come from
-------------------------
* The nodelets' private parameters, from the C++ sources (src/nodelets/*.cpp; the helpers of
  src/ros/*.cpp and include/sterling/ros/*.hpp, where ros_glue's param helpers live). A read is a
  call of ``NodeHandle::getParam / getParamCached / param / hasParam`` or of a helper, found by
  analysing the helpers themselves (not by a fixed list): a helper reads its string parameter when
  its body passes it, or a loop variable ranging over ``{name, "robot/" + name}``, to a read
  (``typedParam`` -> ``paramInRange``, ``paramString``, ``paramBool``, ``frameParam``, which also
  reads ``robot/NAME``); a helper that reads fixed names (``loadBevSpec``: ``bev/...``; the
  ``NodeletDiagnostics`` constructor: ``diagnostic_period``) adds them to every nodelet that calls
  it; ``loadNavigatorParams(pnh, "planner")`` reads ``planner/FIELD`` for every field that
  ``core::visitNavigatorFields`` names; ``rejectUnknownKeys(pnh, NS, {"a", ...})`` names the keys
  ``NS/a`` its section accepts. Names are built from string expressions: literals, ``+``, local
  ``std::string`` variables (``base = "ipt/streams/" + name + "/"``); a value known only at run time
  (a stream's name) is the wildcard ``*``, which matches the README's upper-case placeholder
  (``~ipt/streams/NAME/rate``). A name that only holds other names (``ipt/streams``, ``planner``)
  is a mapping, not a parameter, and is dropped.
* The keys of every robot YAML: the files in config/ whose top level has a ``robot:`` mapping
  (spot.yaml, jackal.yaml), and the overlays of config/views/ that the launch files load on top of
  one (full.yaml). A key is a path to a value that is not a mapping. Robot-specific data are not
  keys: a list value (``robot/footprint``, ``camera/position``, ``ipt/joints``, the noise pairs) is
  one parameter, its elements are data; the names of the IPT streams under ``ipt/streams`` (imu,
  legs, feet: which a robot has is data) match the README's placeholder segment (``NAME``).
* The keys of config/training.yaml, ``section.key`` as the README writes them.

What counts as documented
-------------------------
A row of a README parameter table: a table whose header has a ``type`` column, a ``unit`` column
and a value column (``default``, or one column per robot, e.g. ``Spot | Jackal``), with the type
and a value filled in (the unit may be empty, as the README leaves it for strings and
dimensionless values). The names of a row are the backticked names of its first cell, with the
README's conventions: ``~`` (the private namespace) is dropped; a bare name after a full one takes
its prefix (``camera/fx``, ``fy`` -> ``camera/fy``; ``cluster.n_init``, ``seed`` ->
``cluster.seed``); a table introduced by "Parameters ``~planner/*``" holds bare names under
``planner/``; an upper-case segment (``NAME``) is a placeholder. Prose ("``~tf_tolerance``,
double, 0.5 s") is not a table row.

A nodelet's parameter must be in its own section (``### sterling/PlannerNodelet``), in a table of
the nodelets' chapter outside any nodelet's section (for parameters every nodelet reads), or in the
robot-YAML table (per-robot columns, e.g. ``robot/base_frame``): the planner's ``~tf_tolerance`` is
not documented by the BEV nodelet's row of the same name. A YAML key may be documented anywhere.
"""
import functools
import itertools
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
NODELET_FILES = "src/nodelets/*.cpp"
HELPER_FILES = ("include/sterling/ros/*.hpp", "src/ros/*.cpp")
VISITOR_FILES = "include/sterling/core/*.hpp"
HANDLE_METHODS = ("getParam", "getParamCached", "param", "hasParam")  # first argument: the name
WILD = "*"
KNOWN = "known key"  # a name listed as a section's known key: a read elsewhere is the better location

# Names the parser finds that are not parameters: none today. Each entry: name -> one-line reason.
NOT_PARAMETERS = {}


# ----------------------------------------------------------------------------------------------
# C++ scanning
# ----------------------------------------------------------------------------------------------

def strip_comments(src):
    """`src` with comments and preprocessor lines blanked (newlines kept), string literals intact."""
    out, i, n = [], 0, len(src)
    while i < n:
        c = src[i]
        if c in "\"'":
            j = i + 1
            while j < n and src[j] != c:
                j += 2 if src[j] == "\\" else 1
            out.append(src[i:j + 1])
            i = j + 1
        elif src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
        else:
            out.append(c)
            i += 1
    return re.sub(r"(?m)^[ \t]*#.*$", lambda m: " " * len(m.group(0)), "".join(out))


def skip_string(text, i):
    """Index after the string or char literal starting at text[i]."""
    q, j = text[i], i + 1
    while j < len(text) and text[j] != q:
        j += 2 if text[j] == "\\" else 1
    return j + 1


def matching(text, i):
    """Index of the bracket closing the one at text[i] (strings skipped)."""
    pairs = {"(": ")", "{": "}", "[": "]", "<": ">"}
    stack, j = [], i
    while j < len(text):
        c = text[j]
        if c in "\"'":
            j = skip_string(text, j)
            continue
        if text[i] == "<":  # template arguments: only angle brackets nest, parens inside are skipped
            if c == "(":
                j = matching(text, j) + 1
                continue
            if c in "<>":
                stack.append(c) if c == "<" else stack.pop()
                if not stack:
                    return j
        elif c in "({[":
            stack.append(pairs[c])
        elif c in ")}]":
            if not stack or stack.pop() != c:
                raise ValueError(f"unbalanced {c!r} at {j}")
            if not stack:
                return j
        j += 1
    raise ValueError("unbalanced bracket")


def split_top(text, sep=","):
    """`text` split at `sep` outside brackets and strings."""
    parts, depth, start, j = [], 0, 0, 0
    while j < len(text):
        c = text[j]
        if c in "\"'":
            j = skip_string(text, j)
            continue
        if c in "({[":
            depth += 1
        elif c in ")}]":
            depth -= 1
        elif c == sep and depth == 0:
            parts.append(text[start:j])
            start = j + 1
        j += 1
    parts.append(text[start:])
    return [p.strip() for p in parts if p.strip()]


def call_at(text, j):
    """(arguments, end) of a call whose name ends at text[j] (optional <template args>), else None."""
    k = j
    while k < len(text) and text[k].isspace():
        k += 1
    if k < len(text) and text[k] == "<":
        try:
            k = matching(text, k) + 1
        except (ValueError, IndexError):
            return None
        while k < len(text) and text[k].isspace():
            k += 1
    if k >= len(text) or text[k] != "(":
        return None
    end = matching(text, k)
    return split_top(text[k + 1:end]), end


def string_literals(expr):
    """The string literals of `expr`, in order."""
    return [m.group(1).encode().decode("unicode_escape") for m in re.finditer(r'"((?:[^"\\]|\\.)*)"', expr)]


class Function:
    """A function defined in a helper file: name, parameters [(type, name, default)], code."""

    def __init__(self, name, params, code, offset, path, src):
        self.name, self.params, self.code, self.offset, self.path, self.src = name, params, code, offset, path, src
        self.reads = {}  # template (placeholders \0i\0 for string parameter i) -> provenance
        self.known_ns = None  # index of the namespace parameter when it takes a set of known keys

    def line(self, pos):
        return self.src.count("\n", 0, self.offset + pos) + 1


KEYWORDS = {"if", "for", "while", "switch", "catch", "return", "sizeof", "decltype", "static_assert"}


def functions_in(path):
    """The functions defined (with a body) in the C++ file `path`, at namespace or class scope."""
    src = strip_comments(path.read_text())
    found, i, boundary = [], 0, 0
    while i < len(src):
        c = src[i]
        if c in "\"'":
            i = skip_string(src, i)
            continue
        if c in ";}":
            boundary = i + 1
        elif c == "{":
            header = src[boundary:i]
            if re.search(r"\bnamespace\b", header) or (re.search(r"\b(class|struct)\b", header) and "(" not in header):
                boundary = i + 1  # transparent: its members are at the next level
            else:
                end = matching(src, i)
                m = re.search(r"([A-Za-z_]\w*)\s*\(", header)
                if m and m.group(1) not in KEYWORDS and not re.search(r"\benum\b", header) \
                        and "=" not in header[:m.start()]:
                    p0 = boundary + m.end() - 1
                    p1 = matching(src, p0)
                    params = []
                    for p in split_top(src[p0 + 1:p1]):
                        decl, _, default = p.partition("=")
                        pm = re.match(r"(.*?)(\w*)\s*$", decl.strip(), re.S)  # an unnamed parameter: ""
                        params.append((pm.group(1).strip(), pm.group(2), default.strip() or None))
                    found.append(Function(m.group(1), params, src[p1 + 1:end], p1 + 1, path, src))
                i, boundary = end + 1, end + 1
                continue
        i += 1
    return found


def visitor_fields():
    """{visitor name: [field names]} for the field visitors of include/sterling/core (v("name", x))."""
    out = {}
    for path in sorted(ROOT.glob(VISITOR_FILES)):
        for f in functions_in(path):
            if len(f.params) == 2 and "&&" in f.params[1][0]:
                v = f.params[1][1]
                names = [m.group(1) for m in re.finditer(rf'\b{v}\s*\(\s*"([^"]+)"', f.code)]
                if names:
                    out[f.name] = names
    return out


class Scope:
    """Evaluates string expressions in a piece of code: literals, `+`, std::string variables
    (the nearest definition before the use), range-for loops over {a, b}, string parameters
    (placeholders) and visitor lambdas' `const char* field` (the visitor's field names)."""

    def __init__(self, code, params=(), visitors=None):
        self.code = code
        self.params = {name: i for i, (typ, name, _) in enumerate(params) if "string" in typ or "char" in typ}
        self.defs = []  # (position, variable, [alternative expressions] or literal list)
        for m in re.finditer(r"\b(?:const\s+)?std::string\s*&?\s*(\w+)\s*=\s*([^;]+);", code):
            self.defs.append((m.start(), m.group(1), [m.group(2)], False))
        for m in re.finditer(r"\bfor\s*\(\s*(?:const\s+)?(?:std::string|auto)\s*&?\s*(\w+)\s*:\s*\{", code):
            brace = m.end() - 1
            self.defs.append((m.start(), m.group(1), split_top(code[brace + 1:matching(code, brace)]), False))
        for name, fields in (visitors or {}).items():
            for m in re.finditer(rf"\b{name}\s*\(\s*\w+\s*,\s*\[[^\]]*\]\s*\(\s*const\s+char\s*\*\s*(\w+)", code):
                self.defs.append((m.start(), m.group(1), fields, True))
        self.defs.sort()

    def values(self, expr, pos, depth=0):
        """The alternative values of `expr` at `pos`; unknown parts are WILD."""
        alternatives = [[]]
        for term in split_top(expr, "+"):
            term = re.sub(r"^std::string\s*\((.*)\)$", r"\1", term.strip(), flags=re.S).strip()
            if re.fullmatch(r'(?:"(?:[^"\\]|\\.)*"\s*)+', term):
                options = ["".join(string_literals(term))]
            elif re.fullmatch(r"\w+", term) and depth < 10:
                options = self.variable(term, pos, depth)
            else:
                options = [WILD]
            alternatives = [a + [o] for a in alternatives for o in options]
        return ["".join(a) for a in alternatives]

    def variable(self, name, pos, depth):
        for p, var, exprs, literal in reversed(self.defs):
            if var == name and p < pos:
                if literal:
                    return list(exprs)
                return [v for e in exprs for v in self.values(e, p, depth + 1)]
        if name in self.params:
            return [f"\0{self.params[name]}\0"]
        return [WILD]


def calls(code, names):
    """(name, arguments, position) of every call of a free function in `names` (also as
    std::make_unique<NAME>(...)), and of a NodeHandle method of HANDLE_METHODS as
    (method, [handle] + arguments)."""
    out = []
    for m in re.finditer(r"(?<![\w.>:])(?:\w+::)*(\w+)", code):
        if m.group(1) in names:
            c = call_at(code, m.end())
            if c:
                out.append((m.group(1), c[0], m.start()))
    for m in re.finditer(r"\bmake_(?:unique|shared)\s*<", code):
        close = matching(code, m.end() - 1)
        name = code[m.end():close].strip().split("::")[-1]
        c = call_at(code, close + 1) if name in names else None
        if c:
            out.append((name, c[0], m.start()))
    for m in re.finditer(r"\b(\w+)\s*(?:\.|->)\s*(" + "|".join(HANDLE_METHODS) + r")\b", code):
        c = call_at(code, m.end())
        if c and c[0]:
            out.append((m.group(2), [m.group(1)] + c[0], m.start()))
    return sorted(out, key=lambda c: c[2])


def instantiate(template, args):
    """`template` with each placeholder \0i\0 replaced by the alternatives of argument i."""
    parts = re.split(r"\0(\d+)\0", template)
    options = [[p] if k % 2 == 0 else args[int(p)] for k, p in enumerate(parts)]
    return ["".join(c) for c in itertools.product(*options)]


def analyse_helpers():
    """The helper functions, each with the names (templates) it reads, to a fixed point."""
    visitors = visitor_fields()
    helpers = {}
    for pattern in HELPER_FILES:
        for path in sorted(ROOT.glob(pattern)):
            for f in functions_in(path):
                helpers.setdefault(f.name, []).append(f)
    for overloads in helpers.values():
        for f in overloads:
            f.scope = Scope(f.code, f.params, visitors)
            sets = [i for i, (t, _, _) in enumerate(f.params) if re.search(r"set\s*<\s*std::string", t)]
            f.known_set = sets[0] if sets else None
    changed = True
    while changed:
        changed = False
        readers = {name for name, fs in helpers.items() if any(f.reads for f in fs)}
        for overloads in helpers.values():
            for f in overloads:
                for name, args, pos in calls(f.code, readers):
                    where = f"{f.path.relative_to(ROOT)}:{f.line(pos)}"
                    for t, origin in read_names(name, args, pos, f.scope, helpers):
                        if t not in f.reads or (f.reads[t].endswith(KNOWN) and origin != KNOWN):
                            f.reads[t] = where + " " + KNOWN if origin == KNOWN else origin or where
                            changed = True
                if f.known_set is not None and f.known_ns is None:
                    ns = [t for t in f.reads if re.fullmatch(r"\0\d+\0", t)]
                    if ns:
                        f.known_ns = int(ns[0].strip("\0"))
                        changed = True
    return helpers


def helper_args(f, args, scope, pos):
    """Alternatives of each string argument of a call of `f` (defaults for missing ones)."""
    out = {}
    for i, (typ, _, default) in enumerate(f.params):
        expr = args[i] if i < len(args) else default
        if expr is not None and i in f.scope.params.values():
            out[i] = scope.values(expr, pos) if i < len(args) else f.scope.values(expr, 0)
    return out


def read_names(name, args, pos, scope, helpers):
    """[(template, origin)] of the names read by one call (templates in the caller's placeholders);
    origin: where a helper reads a name it fixes itself (e.g. "diagnostic_period"), KNOWN for a
    key of rejectUnknownKeys' set (accepted, so a parameter), else None (built at this call)."""
    if name in HANDLE_METHODS:
        return [(t, None) for t in scope.values(args[1], pos)]
    out = []
    for f in helpers.get(name, []):
        if len(args) > len(f.params):
            continue
        alts = helper_args(f, args, scope, pos)
        for t, where in f.reads.items():
            fixed = "\0" not in t
            out += [(n, where if fixed else None) for n in instantiate(t, alts)]
        if f.known_ns is not None and f.known_set < len(args) and args[f.known_set].startswith("{"):
            for key in string_literals(args[f.known_set]):
                out += [(ns + "/" + key, KNOWN) for ns in alts[f.known_ns]]
    return out


def normalise(name):
    """A parameter path: no leading ~ or /, a segment holding a wildcard is the wildcard."""
    segments = name.lstrip("~/").split("/")
    return "/".join(WILD if WILD in s else s for s in segments)


def drop_mappings(names):
    """`names` without those that only hold other names (ipt/streams holds ipt/streams/*/rate)."""
    return {n: w for n, w in names.items() if not any(o.startswith(n + "/") for o in names)}


@functools.lru_cache(maxsize=None)
def nodelet_names():
    """{README nodelet name (nodelets.xml): {parameter: 'file:line (via ...)'}}, and the handles read through."""
    helpers = analyse_helpers()
    readers = {name for name, fs in helpers.items() if any(f.reads for f in fs)}
    xml = (ROOT / "nodelets.xml").read_text()
    classes = dict((t, n) for n, t in re.findall(r'<class\s+name="([^"]+)"\s+type="([^"]+)"', xml))
    out, handles = {}, set()
    for path in sorted(ROOT.glob(NODELET_FILES)):
        src = strip_comments(path.read_text())
        exported = re.findall(r"PLUGINLIB_EXPORT_CLASS\(\s*([\w:]+)\s*,", src)
        assert exported, f"{path}: no PLUGINLIB_EXPORT_CLASS"
        scope = Scope(src)
        names = {}
        for name, args, pos in calls(src, readers):
            line = src.count("\n", 0, pos) + 1
            if name in HANDLE_METHODS:
                handles.add(args[0])
            for t, origin in read_names(name, args, pos, scope, helpers):
                here = f"{path.relative_to(ROOT)}:{line}"
                t = normalise(t)
                if origin == KNOWN:
                    names.setdefault(t, here + " " + KNOWN)
                elif t not in names or names[t].endswith(KNOWN):
                    names[t] = here + (f" via {name}, {origin.replace(' ' + KNOWN, '')}" if origin else "")
        for cls in exported:
            out[classes.get(cls, cls.replace("::", "/"))] = drop_mappings(names)
    for overloads in helpers.values():
        handles |= {args[0] for f in overloads for _, args, _ in calls(f.code, set())}
    return out, handles, helpers


def private_handles():
    """Variables bound to a nodelet's private NodeHandle, and the helpers' `pnh` parameters."""
    names = {"pnh"}
    for path in ROOT.glob(NODELET_FILES):
        names |= set(re.findall(r"(\w+)\s*=\s*getPrivateNodeHandle\s*\(", path.read_text()))
    return names


# ----------------------------------------------------------------------------------------------
# YAML keys
# ----------------------------------------------------------------------------------------------

def yaml_keys(data, prefix, sep):
    """Paths to the values of `data` that are not mappings."""
    out = []
    for k, v in data.items():
        path = f"{prefix}{sep}{k}" if prefix else str(k)
        out += yaml_keys(v, path, sep) if isinstance(v, dict) and v else [path]
    return out


@functools.lru_cache(maxsize=None)
def load_yaml(path):
    return yaml.load(path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)) or {}


def robot_yamls():
    """config/*.yaml with a top-level `robot:` mapping, then the view overlays of config/views."""
    files = [p for p in sorted(ROOT.glob("config/*.yaml")) if isinstance(load_yaml(p).get("robot"), dict)]
    return files + sorted(ROOT.glob("config/views/*.yaml"))


def robot_names():
    """The robots' names (spot, jackal): the README's per-robot value columns."""
    return {load_yaml(p)["robot"]["name"].lower() for p in robot_yamls() if "robot" in load_yaml(p)}


def robot_yaml_keys():
    """{key: file} of the robot YAMLs (see the module docstring for what is a key)."""
    out = {}
    for path in robot_yamls():
        for k in yaml_keys(load_yaml(path), "", "/"):
            out[k] = ", ".join(filter(None, [out.get(k), str(path.relative_to(ROOT))]))
    return out


def training_keys():
    path = ROOT / "config/training.yaml"
    return {k: str(path.relative_to(ROOT)) for k in yaml_keys(load_yaml(path), "", ".")}


# ----------------------------------------------------------------------------------------------
# README tables
# ----------------------------------------------------------------------------------------------

def cells(line):
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]


def row_names(cell, namespace):
    """The parameter names of a table row's first cell, in the README's conventions."""
    tokens = [t.strip().lstrip("~") for t in re.findall(r"`([^`]+)`", cell)]
    out, prefix = [], ""
    for k, t in enumerate(tokens):
        if not re.fullmatch(r"[\w./*]+", t):
            continue
        if k == 0:
            cut = max(t.rfind("/"), t.rfind("."))
            prefix = t[:cut + 1] if cut >= 0 else ""
        elif "/" not in t and "." not in t:
            t = prefix + t
        if namespace and "/" not in t and "." not in t:
            t = namespace + "/" + t
        out.append("/".join(WILD if re.fullmatch(r"[A-Z][A-Z0-9_]*", s) else s for s in t.split("/")))
    return out


def readme_rows(text, robots):
    """[(name, h2, h3, robot_table, line)] for every documented row of a parameter table."""
    rows, h2, h3, fence, paragraph, text_ongoing = [], None, None, False, [], False
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        line, s = lines[i], lines[i].strip()
        if s.startswith("```"):
            fence = not fence
        elif not fence and re.match(r"#{2,3} ", line):
            level, title = line.split(" ", 1)
            title = title.strip().strip("`")
            h2, h3 = (title, None) if level == "##" else (h2, title)
            paragraph = []
        elif not fence and s.startswith("|") and i + 1 < len(lines) and re.fullmatch(r"\|[\s|:-]+\|", lines[i + 1].strip()):
            header = [c.lower() for c in cells(s)]
            values = [k for k, c in enumerate(header) if "default" in c or c in robots]
            j = i + 2
            if "type" in header and "unit" in header and values:
                t = header.index("type")
                m = re.search(r"`~?([\w/]+)/\*`", " ".join(paragraph))
                namespace = m.group(1) if m else None
                robot_table = any(header[k] in robots for k in values)
                while j < len(lines) and lines[j].strip().startswith("|"):
                    row = cells(lines[j])
                    if len(row) == len(header) and row[t] and any(row[k] for k in values):
                        for name in row_names(row[0], namespace):
                            rows.append((name, h2, h3, robot_table, j + 1))
                    j += 1
            while j < len(lines) and lines[j].strip().startswith("|"):
                j += 1
            i, paragraph = j, []
            continue
        elif not fence and s:
            paragraph = (paragraph if text_ongoing else []) + [s]  # the paragraph just before a table
        text_ongoing = bool(s) and not fence
        i += 1
    return rows


def matches(readme_name, name):
    """A README name documents `name` (a README wildcard segment matches any one segment)."""
    a, b = readme_name.split("/"), name.split("/")
    return len(a) == len(b) and all(x == y or x == WILD for x, y in zip(a, b))


def undocumented(text=None):
    """{'nodelets'|'robot yaml'|'training yaml': [(name, where, note)]} of the names without a row."""
    text = (ROOT / "README.md").read_text() if text is None else text
    rows = readme_rows(text, robot_names())
    chapter = {h2 for _, h2, h3, _, _ in rows if h3 and h3.startswith("sterling/")}  # "Runtime: the nodelets"

    def where_documented(name):
        return [(h2, h3, robot, line) for r, h2, h3, robot, line in rows if matches(r, name)]

    missing = {"nodelets": [], "robot yaml": [], "training yaml": []}
    by_nodelet, _, _ = nodelet_names()
    for nodelet, names in sorted(by_nodelet.items()):
        for name, where in sorted(names.items()):
            if name in NOT_PARAMETERS:
                continue
            found = where_documented(name)
            ok = [f for f in found if f[2] or f[1] == nodelet or (f[0] in chapter and f[1] is None)]
            if not ok:
                elsewhere = "; has a row only under " + ", ".join(sorted({str(f[1] or f[0]) for f in found})) if found else ""
                missing["nodelets"].append((f"{nodelet}: ~{name}", "read at " + where, elsewhere))
    for group, keys in (("robot yaml", robot_yaml_keys()), ("training yaml", training_keys())):
        for name, where in sorted(keys.items()):
            if name not in NOT_PARAMETERS and not where_documented(name):
                missing[group].append((name, "key of " + where, ""))
    return missing


def report(items):
    return "\n".join(f"  {name}  ({where}){note}" for name, where, note in items)


# ----------------------------------------------------------------------------------------------
# Tests
# ----------------------------------------------------------------------------------------------

def test_the_parser_finds_the_parameters():
    """A broken parser must not pass by finding nothing: counts, and one name per feature it uses."""
    by_nodelet, handles, helpers = nodelet_names()
    assert {"sterling/BevNodelet", "sterling/IptNodelet", "sterling/CostmapNodelet",
            "sterling/PlannerNodelet"} <= set(by_nodelet)
    assert handles <= private_handles(), f"a parameter read through a public NodeHandle: {handles - private_handles()}"
    for helper in ("typedParam", "paramInRange", "paramString", "paramBool", "frameParam", "rejectUnknownKeys",
                   "loadBevSpec", "loadNavigatorParams", "NodeletDiagnostics"):
        assert any(f.reads for f in helpers.get(helper, [])), f"helper {helper} reads nothing: parser out of date"
    assert not any(f.reads for f in helpers.get("checkedFrame", [])), "checkedFrame only validates a value"
    fields = visitor_fields().get("visitNavigatorFields", [])
    assert len(fields) >= 40, fields
    planner = by_nodelet["sterling/PlannerNodelet"]
    assert {"planner/" + f for f in fields} <= set(planner)  # the visitor lambda of loadNavigatorParams
    assert {"tf_tolerance", "goal_transform_max_age", "odom_frame", "robot/odom_frame", "base_frame",
            "robot/base_frame", "diagnostic_period"} <= set(planner)  # frameParam's fallback, the diagnostics' ctor
    assert {"bev/resolution", "bev/x_min", "bev/x_max", "bev/half_width", "image_transport"} <= set(by_nodelet["sterling/BevNodelet"])
    assert {"ipt/window", "ipt/streams/*/topic", "ipt/streams/*/rate", "ipt/streams/*/bins", "ipt/joints",
            "robot/kind"} <= set(by_nodelet["sterling/IptNodelet"])  # base + literal, getParam, rejectUnknownKeys' set
    assert {"model", "costmap/frame", "costmap/novelty", "costmap/preference_order"} <= set(by_nodelet["sterling/CostmapNodelet"])
    assert by_nodelet["sterling/ZeroCopyProbe"] == {"topic": by_nodelet["sterling/ZeroCopyProbe"]["topic"]}
    distinct = set().union(*by_nodelet.values())
    assert len(distinct) >= 70, sorted(distinct)
    assert sum(map(len, by_nodelet.values())) >= 75
    assert all(n and n != WILD and "\0" not in n and not n.startswith(WILD) for n in distinct), sorted(distinct)
    assert "ipt/streams" not in distinct and "planner" not in distinct  # mappings, not parameters
    robot = robot_yaml_keys()
    assert len(robot) >= 90 and {"camera/fx", "sim/lighting/vignetting", "ipt/streams/imu/rate", "robot/footprint"} <= set(robot)
    training = training_keys()
    assert len(training) >= 30 and "extract.skip_start" in training and "utility.margin" in training
    rows = readme_rows((ROOT / "README.md").read_text(), robot_names())
    names = {r[0] for r in rows}
    assert len(names) >= 150
    assert {"planner/alpha", "camera/fy", "cluster.seed", "ipt/streams/*/rate", "sim/scan/frame", "bev/x_max"} <= names


def test_every_nodelet_parameter_is_documented():
    missing = undocumented()["nodelets"]
    assert not missing, "nodelet parameters without a README table row (type, default, unit) in their section:\n" + report(missing)


def test_every_robot_yaml_key_is_documented():
    missing = undocumented()["robot yaml"]
    assert not missing, "robot YAML keys without a README table row (type, default, unit):\n" + report(missing)


def test_every_training_yaml_key_is_documented():
    missing = undocumented()["training yaml"]
    assert not missing, "config/training.yaml keys without a README table row (type, default, unit):\n" + report(missing)


@pytest.mark.parametrize("row, name, group", [
    ("| `~costmap/novel_cost` |", "sterling/CostmapNodelet: ~costmap/novel_cost", "nodelets"),
    ("| `alpha` |", "sterling/PlannerNodelet: ~planner/alpha", "nodelets"),
    ("| `~ipt/streams/NAME/rate` |", "sterling/IptNodelet: ~ipt/streams/*/rate", "nodelets"),
    ("| `camera/fx`, `fy`, `cx`, `cy` |", "camera/cy", "robot yaml"),
    ("| `cluster.n_init`, `examples`, `seed` |", "cluster.seed", "training yaml"),
])
def test_a_removed_or_incomplete_row_is_reported(row, name, group):
    """The check can fail: without the row, or with the row's type cell emptied, the name is reported."""
    text = (ROOT / "README.md").read_text()
    lines = [l for l in text.split("\n") if l.strip().startswith(row)]
    assert len(lines) == 1, f"the README row {row!r} changed: update this test"
    assert name not in [n for n, _, _ in undocumented(text)[group]]
    removed = text.replace(lines[0] + "\n", "")
    assert name in [n for n, _, _ in undocumented(removed)[group]]
    cols = cells(lines[0])
    cols[1] = ""
    blank_type = text.replace(lines[0], "| " + " | ".join(cols) + " |")
    assert name in [n for n, _, _ in undocumented(blank_type)[group]]
