"""Pictures of scenes for people: points coloured by segment, names at centres.

matplotlib with the Agg backend is the headless path (open3d's renderer needs
a GPU context this class of machine does not have).
"""

from __future__ import annotations

import os

import numpy as np

from neurosym.atomic import atomic_output
from neurosym.scene import Scene


def _colours(n: int) -> np.ndarray:
    import matplotlib

    cmap = matplotlib.colormaps["tab20"]
    return np.array([cmap(i % 20) for i in range(n)])


def render_scene(scene: Scene, out: str | os.PathLike, title: str | None = None) -> None:
    """Write a PNG with a view from the robot and a top-down view of the scene."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = _colours(scene.num_segments)
    fig = plt.figure(figsize=(12, 5.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    pts, seg = scene.points, scene.segment
    step = max(1, len(pts) // 20000)  # keep the picture light for big clouds
    ax3.scatter(pts[::step, 0], pts[::step, 1], pts[::step, 2], c=colours[seg[::step]], s=1)
    ax2.scatter(pts[::step, 0], pts[::step, 1], c=colours[seg[::step]], s=1)
    for i, name in enumerate(scene.names):
        own = scene.segment_points(i)
        if not len(own):
            continue
        c = own.mean(axis=0)
        ax3.text(c[0], c[1], c[2], name, fontsize=7)
        ax2.annotate(name, (c[0], c[1]), fontsize=7, ha="center")
    hidden = scene.unobserved_names
    ax3.set(xlabel="x (m, right)", ylabel="y (m, away)", zlabel="z (m, up)")
    ax3.view_init(elev=20, azim=-90)  # from behind the robot, looking along +y
    ax3.set_title("view from the robot")
    ax2.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="top-down")
    heading = title or (os.path.basename(scene.path) if scene.path else "scene")
    if hidden:
        heading += f"   (unobserved: {', '.join(hidden)})"
    fig.suptitle(heading)
    fig.tight_layout()
    with atomic_output(out, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
