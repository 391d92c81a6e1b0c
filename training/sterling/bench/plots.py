"""Pictures of closed-loop runs over a world's terrain map (the benchmark's env_*.png, drive's
trajectory.png). No ROS, no torch: imported by the benchmark and by drive."""
import numpy as np

from ..io import atomic_path

LABELS = {"sterling-tiers": "STERLING clusters, linear tier costs (ablation)",
          "sterling-runtime": "STERLING, one model, preferences set at runtime",
          "sterling-novelty": "STERLING with novelty scoring (~costmap/novelty)", "geometric": "Geometric-only", "rca": "RCA-like", "ser": "SE-R-like", "supervised": "Fully-Supervised",
          "ganav": "GA-Nav-like (supervised on another domain)",
          "sterling": "STERLING (ours)", "demonstration": "Demonstration (ground-truth costs)"}
COLOURS = {"sterling-tiers": "#17becf", "sterling-runtime": "#8c564b", "sterling-novelty": "#e377c2", "geometric": "#d62728", "rca": "#ff7f0e", "ser": "#9467bd", "supervised": "#1f77b4", "ganav": "#7f7f7f",
           "sterling": "#2ca02c", "demonstration": "#000000"}

TERRAIN_COLOURS = {"cement_sidewalk": "#c8c8c8", "pebble_sidewalk": "#a89f91", "red_bricks": "#b5523b",
                   "yellow_bricks": "#d9b84a", "dirt": "#8b6b4a", "mulch": "#5a3a22", "grass": "#6aa84f",
                   "marble_rocks": "#e8e4dc", "bush": "#2f5d2a", "sand": "#e6cf9a"}


def draw_terrain(ax, world, alpha=0.8, labels=None):
    """The world's terrain map on a matplotlib axis in world metres; returns the label map."""
    from matplotlib.colors import ListedColormap

    if labels is None:
        labels, _ = world.label_map()
    names = world.library.names
    cmap = ListedColormap([TERRAIN_COLOURS.get(n, "#888888") for n in names])
    ax.imshow(labels, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5, interpolation="nearest",
              extent=[world.x_min, world.x_max, world.y_min, world.y_max], alpha=alpha)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    return labels


def save_figure(fig, path, dpi):
    """tight_layout, an atomic PNG write, and the figure closed."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    plt.close(fig)


def plot_env(world, env, tiers, trajs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(9, 6))
    labels = draw_terrain(ax, world, alpha=0.8)
    names = world.library.names
    for method, ts in trajs.items():
        for k, t in enumerate(ts):
            ax.plot(t[:, 0], t[:, 1], color=COLOURS.get(method, "#2ca02c"), lw=2.2 if method == "demonstration" else 1.4,
                    ls="--" if method == "demonstration" else "-", alpha=0.9,
                    label=LABELS.get(method, method) if k == 0 else None)  # `drive` of an export: its metadata method
    ev = world.evaluation
    ax.plot(*ev.start[:2], "o", color="white", mec="black", ms=9)
    ax.plot(*ev.goal, "*", color="gold", mec="black", ms=16)
    present = sorted(set(np.unique(labels).tolist()))
    handles = [Patch(color=TERRAIN_COLOURS.get(names[i], "#888888"), label=names[i]) for i in present]
    leg1 = ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="terrain", fontsize=8)
    ax.add_artist(leg1)
    ax.legend(loc="lower left", bbox_to_anchor=(1.01, 0.0), fontsize=8, title="method")
    # A benchmark column ("6 (a)") names its world; `drive`'s spec is the world itself ("env6", variant b).
    head = (f"Env. {env.name} ({env.world})" if env.name != env.world
            else env.world + (f" ({env.variant})" if env.variant else ""))
    ax.set_title(f"{head}: {' > '.join('='.join(t) for t in tiers if set(t) & {names[i] for i in present})}", fontsize=9)
    save_figure(fig, path, 110)
