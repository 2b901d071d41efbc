"""Pictures: written in the asked format, not blank, objects over furniture, labels apart,
remembered segments marked at their predicted pose, one numbered mark per plan step."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from neurosym.errors import NeurosymError, SceneError
from neurosym.memory import ObjectMemory
from neurosym.plan import Plan, PlanStep
from neurosym.scene import load_scene
from neurosym.viz import (
    draw_scene,
    picture_format,
    plan_boxes,
    render_scene,
)

ROOT = Path(__file__).resolve().parents[1]
SHELF = ROOT / "examples" / "shelf" / "scene.npz"
OCCLUSION = ROOT / "examples" / "occlusion" / "scene.npz"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def three_steps() -> Plan:
    return Plan(
        "test",
        True,
        (
            PlanStep("pick_place", "cyan_chips", {"x": 0.1, "y": 0.74, "z": 0.145}),
            PlanStep("push", "purple_box", {"dx": 0.05, "dy": -0.02}),
            PlanStep("pick_place", "cyan_chips", {"x": -0.2, "y": 0.74, "z": 0.35}),
        ),
    )


def close_to(pixels: np.ndarray, rgb: np.ndarray, tolerance: float = 40.0) -> np.ndarray:
    return np.linalg.norm(pixels[..., :3].astype(float) - rgb, axis=-1) < tolerance


def test_a_png_is_written_and_is_not_blank(tmp_path: Path) -> None:
    import matplotlib.image

    out = tmp_path / "shelf.png"
    render_scene(load_scene(SHELF), out)
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 20_000
    image = matplotlib.image.imread(out)[..., :3]
    assert image.std() > 0.05
    assert (image.min(axis=-1) < 0.9).mean() > 0.03  # a real share of the pixels is drawn on
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shelf.png"]


@pytest.mark.parametrize(("suffix", "magic"), [(".svg", b"<svg"), (".pdf", b"%PDF")])
def test_the_format_follows_the_extension(tmp_path: Path, suffix: str, magic: bytes) -> None:
    out = tmp_path / f"shelf{suffix.upper()}"
    render_scene(load_scene(SHELF), out)
    head = out.read_bytes()[:2000]
    assert magic in head and b"PNG" not in head[:8]


def test_an_unknown_extension_is_an_error_naming_the_path_and_the_formats() -> None:
    for path in ("x.jpg", "picture"):
        with pytest.raises(NeurosymError) as err:
            picture_format(path)
        assert path in str(err.value) and ".png, .svg, .pdf" in str(err.value)


def test_points_keep_the_scene_colours_and_objects_are_drawn_over_the_shelf() -> None:
    scene = load_scene(SHELF)
    drawing = draw_scene(scene)
    fig = drawing.figure
    fig.canvas.draw()
    pixels = np.asarray(fig.canvas.buffer_rgba())
    ax = fig.axes[1]  # top-down: the shelf's top layer lies over the purple box
    i = scene.index("purple_box")
    box = scene.boxes()
    (x0, y0), (x1, y1) = ax.transData.transform(
        [(box.lo[i, 0], box.lo[i, 1]), (box.hi[i, 0], box.hi[i, 1])]
    )
    height = pixels.shape[0]
    inner = pixels[int(height - y1) + 3 : int(height - y0) - 3, int(x0) + 3 : int(x1) - 3]
    purple = np.median(scene.rgb[scene.segment == i], axis=0)
    shelf = np.median(scene.rgb[scene.segment == scene.index("shelf_top")], axis=0)
    assert close_to(inner, purple).sum() > 5 * close_to(inner, shelf).sum()
    for ax in fig.axes[:2]:  # in both views, the box's points are drawn after the shelf's
        over = [c.get_zorder() for c in ax.collections if _draws(c, scene, "purple_box")]
        under = [c.get_zorder() for c in ax.collections if _draws(c, scene, "shelf_top")]
        assert over and under and min(over) > max(under)


def _draws(collection, scene, name: str) -> bool:
    """Whether a scatter collection holds the first point of segment ``name`` (in any view)."""
    first = scene.segment_points(scene.index(name))[0]
    offsets = np.asarray(collection.get_offsets())
    candidates = (first[[0, 2]], first[[0, 1]])
    return any(np.isclose(offsets, c).all(axis=1).any() for c in candidates)


def test_labels_do_not_overlap() -> None:
    scene = load_scene(SHELF)
    drawing = draw_scene(scene, plan=three_steps())
    drawing.figure.canvas.draw()
    renderer = drawing.figure.canvas.get_renderer()
    for view, labels in drawing.labels.items():
        names = [t.get_text() for t in labels]
        assert sorted(names) == sorted(scene.names), view
        # The text's background box: an Annotation's extent would include its leader line.
        boxes = [t.get_bbox_patch().get_window_extent(renderer) for t in labels]
        boxes += [m.get_bbox_patch().get_window_extent(renderer) for m in drawing.step_marks[view]]
        for a in range(len(boxes)):
            for b in range(a + 1, len(boxes)):
                assert not boxes[a].overlaps(boxes[b]), (view, a, b)


def test_the_plan_gets_one_numbered_mark_per_step_at_its_target() -> None:
    scene = load_scene(SHELF)
    plan = three_steps()
    drawing = draw_scene(scene, plan=plan)
    steps = plan_boxes(scene, plan)
    for view, (h, v) in {"front": (0, 2), "top": (0, 1)}.items():
        marks = drawing.step_marks[view]
        assert [m.get_text() for m in marks] == ["1", "2", "3"]
        assert [m.get_gid() for m in marks] == [f"plan-step-{k}-{view}" for k in (1, 2, 3)]
        for mark, s in zip(marks, steps, strict=True):
            centre = (s.target_lo + s.target_hi) / 2
            assert np.allclose(mark.xy, (centre[h], centre[v]))


def test_plan_boxes_follow_the_skills_and_chain_the_steps() -> None:
    scene = load_scene(SHELF)
    boxes = scene.boxes()
    chips, purple = scene.index("cyan_chips"), scene.index("purple_box")
    first, second, third = plan_boxes(scene, three_steps())
    size = boxes.hi[chips] - boxes.lo[chips]
    assert np.allclose(first.start_lo, boxes.lo[chips])
    bottom_centre = [(first.target_lo[0] + first.target_hi[0]) / 2,
                     (first.target_lo[1] + first.target_hi[1]) / 2, first.target_lo[2]]
    assert np.allclose(bottom_centre, [0.1, 0.74, 0.145])
    assert np.allclose(first.target_hi - first.target_lo, size)
    assert np.allclose(second.target_lo - second.start_lo, [0.05, -0.02, 0.0])
    assert second.index == purple
    assert np.allclose(third.start_lo, first.target_lo)  # where step 1 left it


def test_a_plan_step_on_an_unknown_or_unseen_object_is_an_error() -> None:
    scene = load_scene(SHELF)
    ghost = Plan("g", True, (PlanStep("push", "ghost", {"dx": 0.0, "dy": 0.0}),))
    with pytest.raises(NeurosymError, match="step 1.*ghost"):
        plan_boxes(scene, ghost)
    keep = scene.segment != scene.index("pink_box")
    hidden = replace(scene, points=scene.points[keep], segment=scene.segment[keep],
                     rgb=scene.rgb[keep])
    push = Plan("g", True, (PlanStep("push", "pink_box", {"dx": 0.0, "dy": 0.0}),))
    with pytest.raises(NeurosymError, match="pink_box has no points"):
        plan_boxes(hidden, push)


def test_remembered_segments_are_drawn_hatched_at_the_predicted_pose() -> None:
    from matplotlib.patches import Rectangle

    scene = load_scene(OCCLUSION)
    memory = ObjectMemory()
    memory.update((), {}, scene)
    red = scene.index("red_box")
    keep = scene.segment != red
    view = replace(scene, points=scene.points[keep], segment=scene.segment[keep],
                   rgb=scene.rgb[keep])
    memory.update((), {"red_box": np.array([0.05, 0.04, 0.0])}, view)
    belief = memory.augment(view)
    drawing = draw_scene(belief)
    predicted_lo = scene.boxes().lo[red] + [0.05, 0.04, 0.0]
    for (view_name, (h, v)), ax in zip({"front": (0, 2), "top": (0, 1)}.items(),
                                      drawing.figure.axes, strict=False):
        hatched = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_hatch()]
        assert len(hatched) == 1, view_name
        assert np.allclose(hatched[0].get_xy(), predicted_lo[[h, v]], atol=1e-6)
        assert "red_box (remembered)" in [t.get_text() for t in drawing.labels[view_name]]
    legend = drawing.figure.axes[2].get_legend()
    entries = [t.get_text() for t in legend.get_texts()]
    assert "red_box (remembered)" in entries
    assert any(e.startswith("remembered: where the") for e in entries)


def test_a_bad_remembered_key_is_a_scene_error() -> None:
    scene = load_scene(SHELF)
    scene.extra["remembered"] = np.array(["nobody"])
    with pytest.raises(SceneError, match="'remembered' names nobody"):
        draw_scene(scene)
