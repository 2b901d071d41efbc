"""Pictures of scenes and plans for people.

Two orthographic views, the robot's (front: x right, z up) and top-down
(x right, y away), rather than a 3-D scatter: in 2-D the drawing order can be
chosen, so objects are drawn over furniture (a shelf layer never hides what
stands on it) and labels can be placed where they do not overlap.  Points
keep the scene's own colours where it has them.  Segments filled in from
the object memory (the scene key ``remembered``, written by
:meth:`neurosym.memory.ObjectMemory.augment`) already sit at the memory's
predicted pose and are drawn hatched, so nobody takes them for something the
camera saw.  A plan is drawn on the same views: each step's object box where
the step starts, its target box, an arrow between them and the step number.

matplotlib with the Agg backend is the headless path (open3d's renderer needs
a GPU context this class of machine does not have); the file format follows
the output's extension.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosym.atomic import atomic_output
from neurosym.errors import NeurosymError, SceneError
from neurosym.plan import Plan, PlanStep
from neurosym.scene import Scene

#: Output extensions and the matplotlib format each one is written in.
FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}
#: (name, horizontal axis, vertical axis, depth axis, depth sign): the depth axis
#: orders points so that nearer ones are drawn last (higher for top-down, lower y for front).
VIEWS = (
    ("front", 0, 2, 1, -1.0),
    ("top", 0, 1, 2, +1.0),
)
TITLES = {
    "front": "front, as the robot sees it (x right, z up)",
    "top": "top-down (x right, y away from the robot)",
}
AXIS_NAMES = ("x (m)", "y (m)", "z (m)")
#: Drawing order, bottom to top.
Z_ENVIRONMENT, Z_REMEMBERED, Z_OBJECT, Z_BOX, Z_PLAN, Z_LABEL = 1, 2, 3, 4, 5, 6
#: Points drawn per view at most; a picture of 100,000 points shows no more than one of 20,000.
MAX_POINTS_DRAWN = 20000


@dataclass
class Drawing:
    """A drawn figure and the artists a reader (or a test) may want to find again.

    ``step_marks[view]`` holds the numbered marker of each plan step in that
    view, in step order; ``labels[view]`` the segment name labels.
    """

    figure: object  # matplotlib.figure.Figure, imported lazily
    step_marks: dict[str, list]
    labels: dict[str, list]


@dataclass(frozen=True)
class StepBoxes:
    """Where one plan step takes its object: the box it starts in and the box it aims at."""

    step: PlanStep
    index: int  # the object's segment
    start_lo: np.ndarray
    start_hi: np.ndarray
    target_lo: np.ndarray
    target_hi: np.ndarray


def picture_format(path: str | os.PathLike) -> str:
    """The matplotlib format for ``path``'s extension; any other extension is the user's error."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        shown = f"extension {suffix!r}" if suffix else "no extension"
        raise NeurosymError(
            f"{path}: a picture is written as {', '.join(FORMATS)}, chosen by the extension; "
            f"this path has {shown}."
        )
    return FORMATS[suffix]


def remembered_names(scene: Scene) -> tuple[str, ...]:
    """The segments the object memory filled in (scene key ``remembered``), checked."""
    raw = scene.extra.get("remembered")
    if raw is None:
        return ()
    arr = np.asarray(raw)
    if arr.dtype.kind != "U" or arr.ndim != 1:
        raise SceneError(
            f"{scene.path or '<scene>'}: key 'remembered' must be a 1-D unicode array of segment "
            f"names, got {arr.dtype} with shape {arr.shape}."
        )
    unknown = [n for n in arr.tolist() if n not in scene.names]
    if unknown:
        raise SceneError(
            f"{scene.path or '<scene>'}: key 'remembered' names {', '.join(unknown)}, which the "
            f"scene's 'names' do not list."
        )
    return tuple(arr.tolist())


def plan_boxes(scene: Scene, plan: Plan) -> list[StepBoxes]:
    """Each step's start and target box, steps applied in order to the scene's boxes.

    The target is what the step commands, before physics settles it: a
    ``pick_place`` puts the bottom-centre of the object's box at (x, y, z),
    a ``push`` moves the box by (dx, dy).  A skill of another domain has no
    known target; its box is drawn where it starts.
    """
    boxes = scene.boxes()
    lo, hi = boxes.lo.copy(), boxes.hi.copy()
    out = []
    for k, step in enumerate(plan.steps, start=1):
        if step.object not in scene.names:
            raise NeurosymError(f"plan step {k}: the scene has no segment {step.object!r}.")
        i = scene.index(step.object)
        if np.isnan(lo[i]).any():
            raise NeurosymError(
                f"plan step {k}: {step.object} has no points in this scene, so its box is "
                f"unknown; draw the scene the plan was made on (with --memory if it was)."
            )
        start_lo, start_hi = lo[i].copy(), hi[i].copy()
        size = start_hi - start_lo
        p = step.params
        if step.skill == "pick_place" and {"x", "y", "z"} <= set(p):
            target_lo = np.array([p["x"] - size[0] / 2, p["y"] - size[1] / 2, p["z"]])
        elif step.skill == "push" and {"dx", "dy"} <= set(p):
            target_lo = start_lo + np.array([p["dx"], p["dy"], 0.0])
        else:
            target_lo = start_lo
        lo[i], hi[i] = target_lo, target_lo + size
        out.append(StepBoxes(step, i, start_lo, start_hi, lo[i].copy(), hi[i].copy()))
    return out


def _segment_colours(scene: Scene) -> np.ndarray:
    """(S, 3) one colour per segment: its median rgb, or a tab20 colour without rgb."""
    import matplotlib

    cmap = matplotlib.colormaps["tab20"]
    colours = np.array([cmap(i % 20)[:3] for i in range(scene.num_segments)])
    if scene.rgb is not None:
        for i in range(scene.num_segments):
            own = scene.rgb[scene.segment == i]
            if len(own):
                colours[i] = np.median(own, axis=0) / 255.0
    return colours


def _point_colours(scene: Scene, colours: np.ndarray) -> np.ndarray:
    if scene.rgb is not None:
        return scene.rgb.astype(np.float64) / 255.0
    return colours[scene.segment]


def render_scene(
    scene: Scene,
    out: str | os.PathLike,
    title: str | None = None,
    plan: Plan | None = None,
) -> None:
    """Write a picture of ``scene`` (and ``plan`` on it) in the format of ``out``'s extension."""
    fmt = picture_format(out)
    drawing = draw_scene(scene, title=title, plan=plan)
    save_drawing(drawing, out, fmt)


def save_drawing(drawing: Drawing, out: str | os.PathLike, fmt: str | None = None) -> None:
    import matplotlib.pyplot as plt

    fmt = fmt or picture_format(out)
    try:
        with atomic_output(out, suffix=Path(out).suffix) as tmp:
            drawing.figure.savefig(tmp, dpi=110, format=fmt)
    finally:
        plt.close(drawing.figure)


def draw_scene(scene: Scene, title: str | None = None, plan: Plan | None = None) -> Drawing:
    """The figure: both views, a legend, labels, and the plan's steps when given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    remembered = set(remembered_names(scene))
    steps = plan_boxes(scene, plan) if plan is not None else []
    colours = _segment_colours(scene)
    movable = scene.movable()
    is_object = movable if movable is not None else np.zeros(scene.num_segments, bool)

    fig = plt.figure(figsize=(14, 5.6))
    grid = fig.add_gridspec(1, 3, width_ratios=(1, 1, 0.36))
    axes = {name: fig.add_subplot(grid[0, k]) for k, (name, *_rest) in enumerate(VIEWS)}
    legend_ax = fig.add_subplot(grid[0, 2])
    legend_ax.axis("off")

    pts, seg = scene.points, scene.segment
    point_rgb = _point_colours(scene, colours)
    step = max(1, len(pts) // MAX_POINTS_DRAWN)
    keep = np.arange(0, len(pts), step)
    seg_obj = is_object[seg[keep]]
    seg_mem = np.isin(seg[keep], [scene.index(n) for n in remembered])

    for name, h, v, depth, sign in VIEWS:
        ax = axes[name]
        for mask, z, size, alpha in (
            (~seg_obj & ~seg_mem, Z_ENVIRONMENT, 1.5, 0.55),
            (seg_obj & ~seg_mem, Z_OBJECT, 4.0, 1.0),
        ):
            chosen = keep[mask]
            chosen = chosen[np.argsort(sign * pts[chosen, depth], kind="stable")]
            ax.scatter(pts[chosen, h], pts[chosen, v], c=point_rgb[chosen], s=size,
                       alpha=alpha, linewidths=0, zorder=z, rasterized=True)
        chosen = keep[seg_mem]
        if len(chosen):
            ax.scatter(pts[chosen, h], pts[chosen, v], c=point_rgb[chosen], s=3, alpha=0.35,
                       linewidths=0, zorder=Z_REMEMBERED, rasterized=True)
        _draw_boxes(ax, scene, h, v, colours, is_object, remembered)
        ax.set_xlabel(AXIS_NAMES[h])
        ax.set_ylabel(AXIS_NAMES[v])
        ax.set_title(TITLES[name], fontsize=10)
        ax.set_aspect("equal", adjustable="box")
        ax.grid(True, linewidth=0.3, alpha=0.5)

    step_marks = {name: [] for name, *_ in VIEWS}
    for name, h, v, _depth, _sign in VIEWS:
        step_marks[name] = _draw_plan(axes[name], name, scene, steps, h, v)
        _frame(axes[name], scene, steps, h, v)

    fig.suptitle(_heading(scene, title, plan, remembered), fontsize=11)
    _legend(legend_ax, scene, colours, is_object, remembered, bool(steps))
    fig.tight_layout()
    fig.canvas.draw()  # fixes the axes' final positions, which label placement measures
    labels = {}
    for name, h, v, _depth, _sign in VIEWS:
        labels[name] = _place_labels(
            axes[name], fig, scene, h, v, is_object, remembered, step_marks[name], steps
        )
    return Drawing(fig, step_marks, labels)


def _heading(scene: Scene, title: str | None, plan: Plan | None, remembered: set[str]) -> str:
    heading = title or (os.path.basename(scene.path) if scene.path else "scene")
    if plan is not None:
        verdict = "plan" if plan.found else "partial plan (goal not reached)"
        heading += f"   {verdict}, {len(plan.steps)} step(s), for: {plan.goal}"
    hidden = [n for n in scene.unobserved_names if n not in remembered]
    if hidden:
        heading += f"\nnot in view: {', '.join(hidden)}"
    return heading


def _rect(ax, lo, hi, h: int, v: int, **style):
    from matplotlib.patches import Rectangle

    patch = Rectangle((lo[h], lo[v]), hi[h] - lo[h], hi[v] - lo[v], **style)
    ax.add_patch(patch)
    return patch


def _draw_boxes(ax, scene, h, v, colours, is_object, remembered) -> None:
    """Outline every object's box; remembered segments' boxes dashed and hatched."""
    boxes = scene.boxes()
    for i, name in enumerate(scene.names):
        if np.isnan(boxes.lo[i]).any():
            continue
        if name in remembered:
            _rect(ax, boxes.lo[i], boxes.hi[i], h, v, fill=False, hatch="////",
                  edgecolor=colours[i] * 0.8, linestyle="--", linewidth=1.2, zorder=Z_BOX)
        elif is_object[i]:
            _rect(ax, boxes.lo[i], boxes.hi[i], h, v, fill=False, edgecolor=colours[i] * 0.7,
                  linewidth=1.0, zorder=Z_BOX)


def _step_colour(k: int):
    import matplotlib

    return matplotlib.colormaps["tab10"](k % 10)


def _draw_plan(ax, view: str, scene: Scene, steps: list[StepBoxes], h: int, v: int) -> list:
    """Start box, target box, arrow, moved points and one numbered mark per step."""
    from matplotlib.patches import FancyArrowPatch

    marks = []
    for k, s in enumerate(steps, start=1):
        colour = _step_colour(k - 1)
        _rect(ax, s.start_lo, s.start_hi, h, v, fill=False, edgecolor=colour, linewidth=1.8,
              zorder=Z_PLAN)
        _rect(ax, s.target_lo, s.target_hi, h, v, facecolor=(*colour[:3], 0.12),
              edgecolor=colour, linestyle="--", linewidth=1.8, zorder=Z_PLAN)
        own = scene.segment_points(s.index)  # where the scene saw it, before any step
        moved = own - own.min(axis=0) + s.target_lo
        ax.scatter(moved[:, h], moved[:, v], color=colour, s=2, alpha=0.35, linewidths=0,
                   zorder=Z_PLAN, rasterized=True)
        a = (s.start_lo + s.start_hi) / 2
        b = (s.target_lo + s.target_hi) / 2
        if np.hypot(b[h] - a[h], b[v] - a[v]) > 1e-4:
            ax.add_patch(FancyArrowPatch((a[h], a[v]), (b[h], b[v]), arrowstyle="-|>",
                                         mutation_scale=12, color=colour, linewidth=1.5,
                                         zorder=Z_PLAN, shrinkA=0, shrinkB=0))
        mark = ax.annotate(str(k), (b[h], b[v]), ha="center", va="center", fontsize=8,
                           fontweight="bold", color="white", zorder=Z_LABEL + 1,
                           bbox=dict(boxstyle="circle,pad=0.25", fc=colour, ec="white", lw=0.8))
        mark.set_gid(f"plan-step-{k}-{view}")
        marks.append(mark)
    return marks


def _frame(ax, scene: Scene, steps: list[StepBoxes], h: int, v: int) -> None:
    """Axis limits around the points and the plan's targets, with room for labels."""
    corners = [scene.points[:, [h, v]]]
    for s in steps:
        corners.append(np.array([s.target_lo[[h, v]], s.target_hi[[h, v]]]))
    every = np.concatenate(corners)
    if not len(every):
        return
    lo, hi = every.min(axis=0), every.max(axis=0)
    pad = np.maximum((hi - lo) * 0.08, 0.02)
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])


def _legend(ax, scene, colours, is_object, remembered, with_plan: bool) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = []
    for i, name in enumerate(scene.names):
        if name in remembered:
            kind = "remembered"
        elif not scene.observed[i]:
            kind = "not in view"
        else:
            kind = "object" if is_object[i] else ("environment" if scene.kind else "segment")
        marker = "o" if is_object[i] else "s"
        handles.append(Line2D([], [], linestyle="", marker=marker, markersize=7,
                              color=colours[i], label=f"{name} ({kind})"))
    if remembered:
        handles.append(Patch(fill=False, hatch="////", linestyle="--", edgecolor="0.3",
                             label="remembered: where the\nmemory predicts it"))
    if with_plan:
        handles.append(Patch(fill=False, edgecolor="0.2", linewidth=1.8,
                             label="step's object where it starts"))
        handles.append(Patch(facecolor=(0.2, 0.2, 0.2, 0.12), edgecolor="0.2", linestyle="--",
                             linewidth=1.8, label="its target box"))
        handles.append(Line2D([], [], linestyle="", marker="o", markersize=10, color="0.2",
                              label="step number (at the target)"))
    ax.legend(handles=handles, loc="upper left", fontsize=8, frameon=False,
              title="segments", title_fontsize=9, borderaxespad=0.0)


# --- labels -----------------------------------------------------------------------------

#: Candidate label offsets in points: the anchor itself, then rings around it.
_RINGS = (0.0, 12.0, 22.0, 34.0, 48.0, 64.0, 84.0)
_ANGLES = np.radians(np.arange(90.0, 450.0, 30.0))


def _anchors(scene: Scene, h: int, v: int, is_object: np.ndarray) -> dict[int, tuple[float, float]]:
    """Where each segment's label points: an object's top; an environment part's own point
    nearest its points' median (a frame's or a table's box centre is empty space)."""
    boxes = scene.boxes()
    out = {}
    for i in range(scene.num_segments):
        own = scene.segment_points(i)
        if not len(own):
            continue
        if is_object[i]:
            out[i] = (float((boxes.lo[i, h] + boxes.hi[i, h]) / 2), float(boxes.hi[i, v]))
        else:
            flat = own[:, [h, v]]
            near = flat[np.argmin(((flat - np.median(flat, axis=0)) ** 2).sum(axis=1))]
            out[i] = (float(near[0]), float(near[1]))
    return out


def _overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Overlap area of box ``a`` (4,) with each of boxes ``b`` (N, 4), as (x0, y0, x1, y1)."""
    if not len(b):
        return np.zeros(0)
    w = np.clip(np.minimum(a[2], b[:, 2]) - np.maximum(a[0], b[:, 0]), 0, None)
    t = np.clip(np.minimum(a[3], b[:, 3]) - np.maximum(a[1], b[:, 1]), 0, None)
    return w * t


def _place_labels(ax, fig, scene, h, v, is_object, remembered, marks, steps) -> list:
    """Greedy placement in display space: objects first, each label at the candidate offset
    with the least overlap with labels already placed, step marks and object boxes, then the
    shortest distance; a label away from its anchor gets a leader line."""
    renderer = fig.canvas.get_renderer()
    scale = fig.dpi / 72.0
    frame = ax.get_window_extent(renderer)
    taken = [m.get_window_extent(renderer).extents for m in marks]
    boxes = scene.boxes()
    obstacles = []
    for i in range(scene.num_segments):
        if is_object[i] and not np.isnan(boxes.lo[i]).any():
            (x0, y0), (x1, y1) = ax.transData.transform(
                [(boxes.lo[i, h], boxes.lo[i, v]), (boxes.hi[i, h], boxes.hi[i, v])]
            )
            obstacles.append((x0, y0, x1, y1))
    for s in steps:
        (x0, y0), (x1, y1) = ax.transData.transform(
            [(s.target_lo[h], s.target_lo[v]), (s.target_hi[h], s.target_hi[v])]
        )
        obstacles.append((x0, y0, x1, y1))
    obstacles = np.array(obstacles).reshape(-1, 4)
    anchors = _anchors(scene, h, v, is_object)
    order = sorted(anchors, key=lambda i: (not is_object[i], i))
    placed = []
    for i in order:
        name = scene.names[i] + (" (remembered)" if scene.names[i] in remembered else "")
        probe = ax.text(0, 0, name, fontsize=7.5)
        ext = probe.get_window_extent(renderer)
        probe.remove()
        w, t = ext.width + 4, ext.height + 2
        ax_, ay_ = ax.transData.transform(anchors[i])
        best, best_cost = (0.0, 0.0), np.inf
        for r in _RINGS:
            for ang in _ANGLES if r else (np.pi / 2,):
                dx, dy = r * np.cos(ang), r * np.sin(ang) + (6.0 if is_object[i] else 0.0)
                cx, cy = ax_ + dx * scale, ay_ + dy * scale
                box = np.array([cx - w / 2, cy - t / 2, cx + w / 2, cy + t / 2])
                outside = (box[0] < frame.x0) | (box[2] > frame.x1)
                outside |= (box[1] < frame.y0) | (box[3] > frame.y1)
                cost = 1e6 * outside
                cost += 1e3 * _overlap(box, np.array(taken).reshape(-1, 4)).sum()
                cost += 30.0 * _overlap(box, obstacles).sum() / max(w * t, 1.0)
                cost += 1.5 * r
                if cost < best_cost:
                    best, best_cost = (dx, dy), cost
        dx, dy = best
        far = np.hypot(dx, dy) > 14
        text = ax.annotate(
            name, anchors[i], xytext=(dx, dy), textcoords="offset points", ha="center",
            va="center", fontsize=7.5, zorder=Z_LABEL,
            bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75),
            arrowprops=dict(arrowstyle="-", color="0.2", lw=0.8) if far else None,
        )
        cx, cy = ax_ + dx * scale, ay_ + dy * scale
        taken.append((cx - w / 2, cy - t / 2, cx + w / 2, cy + t / 2))
        placed.append(text)
    return placed
