"""`rank`: the operator orders the terrain clusters (ties allowed) -> preferences.yaml.

Interactive: a local page (served on 127.0.0.1 only) shows each cluster's example patches with a
tier selector (1 = most preferred; equal tiers are ties) and saves on "Save". Non-interactive:
`--order "2>0=3>1"`, or, on simulated data, `--order-terrains "cement_sidewalk>grass>bush"`,
which ranks each cluster by the terrain most of its patches really are (a simulated operator
looking at the grids; it needs the ground truth that only simulated bags carry).
"""
import base64
import html
import http.server
import json
import logging
import os
import re
import threading

import yaml

from .io import atomic_write_text

log = logging.getLogger("sterling.rank")


class RankError(ValueError):
    pass


ORDER_SYNTAX = "expected cluster ids joined by '>' (preferred over) and '=' (tie), e.g. 2>0=3>1"
TERRAIN_SYNTAX = "expected terrain names joined by '>' (preferred over) and '=' (tie), e.g. cement_sidewalk>grass=dirt>bush"


def _check_syntax(text, item, what, syntax):
    if not isinstance(text, str):
        raise RankError(f"{what} {text!r}: not a string; {syntax}")
    if not text.strip():
        raise RankError(f"{what} {text!r}: is empty; {syntax}")
    # ASCII digits and blanks only, as core::PreferenceOrder (the costmap nodelet's parser) reads them
    if not re.fullmatch(rf"\s*{item}(\s*[>=]\s*{item})*\s*", text, flags=re.ASCII):
        raise RankError(f"{what} {text!r}: malformed; {syntax}")


def parse_order(text, k, what="order"):
    """'2>0=3>1' -> [[2], [0, 3], [1]]; every cluster 0..k-1 exactly once. `what` names the
    source in errors (the option or the file key)."""
    _check_syntax(text, r"\d{1,6}", what, ORDER_SYNTAX)  # the core's longest id
    tiers = [[int(c) for c in tier.split("=")] for tier in re.sub(r"\s+", "", text, flags=re.ASCII).split(">")]
    flat = [c for t in tiers for c in t]
    bad = sorted(set(c for c in flat if not 0 <= c < k))
    if bad:
        raise RankError(f"{what} {text!r}: no cluster {bad[0]} (clusters are 0..{k - 1})")
    dup = sorted(set(c for c in flat if flat.count(c) > 1))
    if dup:
        raise RankError(f"{what} {text!r}: cluster {dup[0]} appears twice")
    missing = sorted(set(range(k)) - set(flat))
    if missing:
        raise RankError(f"{what} {text!r}: clusters {missing} are not ranked (rank all {k})")
    return tiers


def parse_terrain_order(text, what="--order-terrains"):
    """'a>b=c>d' -> [['a'], ['b', 'c'], ['d']]; each terrain at most once."""
    _check_syntax(text, r"[^\s>=]+", what, TERRAIN_SYNTAX)
    tiers = [tier.split("=") for tier in re.sub(r"\s+", "", text, flags=re.ASCII).split(">")]
    flat = [t for tier in tiers for t in tier]
    dup = sorted(set(t for t in flat if flat.count(t) > 1))
    if dup:
        raise RankError(f"{what} {text!r}: terrain {dup[0]!r} appears twice; {TERRAIN_SYNTAX}")
    return tiers


def format_order(tiers):
    return ">".join("=".join(str(c) for c in t) for t in tiers)


def order_from_terrains(clusters, terrain_order):
    """Tiers of clusters from a terrain preference ('a>b=c>d') and each cluster's majority terrain."""
    tiers_t = parse_terrain_order(terrain_order)
    rank = {t: i for i, tier in enumerate(tiers_t) for t in tier}
    by_tier = {}
    for c in clusters["clusters"]:
        maj = c.get("majority_terrain")
        if maj is None:
            raise RankError("--order-terrains needs ground truth in the clusters file (simulated data only)")
        if maj not in rank:
            raise RankError(f"terrain {maj!r} (majority of cluster {c['id']}) is not in {terrain_order!r}")
        by_tier.setdefault(rank[maj], []).append(c["id"])
    return [sorted(by_tier[t]) for t in sorted(by_tier)]


def save_preferences(path, clusters, tiers, source):
    data = {"clusters_file": os.path.abspath(clusters["path"]), "k": clusters["k"], "order": format_order(tiers),
            "tiers": tiers, "source": source}
    majority = {c["id"]: c.get("majority_terrain") for c in clusters["clusters"]}
    if all(majority.values()):
        data["tiers_majority_terrain"] = [[majority[c] for c in t] for t in tiers]
    atomic_write_text(path, yaml.safe_dump(data, sort_keys=False))
    return data


def load_preferences(path, k=None):
    from .config import ConfigError, load_yaml

    if not os.path.isfile(path):
        raise ConfigError(path, None, "file not found (run `python3 -m sterling rank` first)")
    data = load_yaml(path)  # bad YAML, not UTF-8, not a mapping: ConfigError naming the file
    if "order" not in data:
        raise ConfigError(path, "order", "missing: not a preferences file")
    if k is None:
        k = data.get("k")
        if isinstance(k, bool) or not isinstance(k, int) or k < 1:
            raise ConfigError(path, "k", f"expected a positive integer (the number of clusters), got {k!r}")
    try:
        data["tiers"] = parse_order(data["order"], k)
    except RankError as exc:
        raise ConfigError(path, "order", str(exc)) from None
    return data


PAGE = """<!doctype html><html><head><meta charset="utf-8"><title>sterling: rank the terrains</title>
<style>body{{font-family:sans-serif;margin:20px}} .c{{display:flex;align-items:center;margin:10px 0;gap:16px}}
img{{image-rendering:pixelated;border:1px solid #ccc;max-width:70vw}} select{{font-size:16px}}</style></head><body>
<h2>Rank the terrain clusters</h2>
<p>Give each cluster a tier: 1 = most preferred (the robot should drive there), {k} = least preferred.
Clusters with the same tier are ties. Then press <b>Save</b>.</p>
<form id="f">{rows}<button id="save" type="button" onclick="saveRanking()">Save</button></form>
<p id="status"></p>
<script>
function saveRanking() {{
  const tiers = {{}};
  document.querySelectorAll("select").forEach(s => tiers[s.dataset.cluster] = parseInt(s.value));
  fetch("/save", {{method: "POST", headers: {{"Content-Type": "application/json"}}, body: JSON.stringify(tiers)}})
    .then(r => r.text()).then(t => document.getElementById("status").textContent = t);
}}
</script></body></html>"""


def serve(clusters, out_path, port=0, ready=None):
    """Serves the ranking page on 127.0.0.1 until the operator saves; returns the preferences."""
    k = clusters["k"]
    folder = os.path.dirname(clusters["path"])
    rows = []
    for c in clusters["clusters"]:
        with open(os.path.join(folder, c["image"]), "rb") as f:
            b64 = base64.b64encode(f.read()).decode()
        opts = "".join(f'<option value="{t}"{" selected" if t == 1 else ""}>{t}</option>' for t in range(1, k + 1))
        rows.append(f'<div class="c"><select id="tier_{c["id"]}" data-cluster="{c["id"]}">{opts}</select>'
                    f'<div><b>cluster {c["id"]}</b> ({c["size"]} patches)<br>'
                    f'<img alt="cluster {c["id"]}" src="data:image/png;base64,{b64}"></div></div>')
    page = PAGE.format(k=k, rows="".join(rows)).encode()
    result = {}
    done = threading.Event()

    class Handler(http.server.BaseHTTPRequestHandler):
        def log_message(self, *a):
            log.debug("http: " + a[0], *a[1:])

        def _send(self, code, body, ctype="text/plain; charset=utf-8"):
            self.send_response(code)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def do_GET(self):
            if self.path in ("/", "/index.html"):
                self._send(200, page, "text/html; charset=utf-8")
            else:
                self._send(404, b"not found")

        def do_POST(self):
            if self.path != "/save":
                return self._send(404, b"not found")
            try:
                n = int(self.headers.get("Content-Length", "0"))
                tiers = json.loads(self.rfile.read(min(n, 1 << 20)) or b"{}")
                by_tier = {}
                for cid, t in tiers.items():
                    by_tier.setdefault(int(t), []).append(int(cid))
                order = [sorted(by_tier[t]) for t in sorted(by_tier)]
                parse_order(format_order(order), k)  # validates: every cluster once
                result.update(save_preferences(out_path, clusters, order, "web"))
            except (ValueError, RankError) as exc:
                return self._send(400, f"not saved: {exc}".encode())
            self._send(200, f"saved {html.escape(out_path)}: {result['order']}".encode())
            done.set()

    server = http.server.ThreadingHTTPServer(("127.0.0.1", port), Handler)
    url = f"http://127.0.0.1:{server.server_address[1]}/"
    log.info("ranking page: %s (waiting for Save)", url)
    print(url, flush=True)
    if ready is not None:
        ready(url)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        done.wait()
    finally:
        server.shutdown()
        server.server_close()
    return result
