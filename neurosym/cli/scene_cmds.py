"""``neurosym scene ...``: make, convert and export scene files."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

from neurosym.errors import NeurosymError
from neurosym.outputs import check_outputs
from neurosym.scene import Scene, load_scene, save_scene
from neurosym.sensors.rgbd import DEPTH_SCALE

FAMILIES = ("shelf", "table", "drawer")


def register(sub: argparse._SubParsersAction) -> None:
    scene = sub.add_parser("scene", help="make or convert scene files")
    scene_sub = scene.add_subparsers(dest="scene_command", metavar="SUBCOMMAND", required=True)
    new = scene_sub.add_parser("new", help="generate a random simulator scene")
    new.add_argument("--env", choices=FAMILIES, required=True, help="environment family")
    new.add_argument("--objects", type=int, default=None, help="number of objects (default 2-6)")
    new.add_argument(
        "--split", choices=("train", "heldout"), default="train", help="object library to draw from"
    )
    new.add_argument("--seed", type=int, default=0)
    new.add_argument("--out", required=True, help="scene .npz to write")
    new.set_defaults(handler=run_scene_new)

    rgbd = scene_sub.add_parser(
        "from-rgbd",
        help="make a scene from a depth image, an instance mask and the camera calibration",
        description="Back-project the masked pixels of a depth image into the world "
        "frame and clean each segment's cloud (statistical outlier removal). Conventions "
        "(OpenCV pixels and camera axes: x right, y down, z forward; camera-to-world "
        "extrinsics) are in docs/real-robot.md.",
    )
    rgbd.add_argument("--depth", required=True, help="16-bit PNG (see --depth-scale) or .npy (m)")
    rgbd.add_argument("--mask", required=True, help="instance ids, PNG or .npy; 0 = background")
    rgbd.add_argument(
        "--intrinsics", required=True, help='JSON: {"fx", "fy", "cx", "cy"}, "K" or open3d form'
    )
    rgbd.add_argument(
        "--extrinsics", help="JSON 4x4 camera-to-world matrix (default: camera frame = world)"
    )
    rgbd.add_argument("--names", help="lines 'id name [kind]' (default: segment_<id>, no kinds)")
    rgbd.add_argument("--rgb", help="colour image of the same size (PNG or JPEG)")
    rgbd.add_argument(
        "--depth-scale",
        type=float,
        default=DEPTH_SCALE,
        help="PNG depth units per metre (default 1000: millimetres)",
    )
    rgbd.add_argument("--voxel", type=float, help="thin each segment to one point per voxel (m)")
    rgbd.add_argument(
        "--keep-outliers",
        action="store_true",
        help="skip the statistical outlier removal (for masks and depth already cleaned)",
    )
    rgbd.add_argument("--out", required=True, help="scene .npz to write")
    rgbd.set_defaults(handler=run_scene_from_rgbd)

    ply = scene_sub.add_parser(
        "from-ply",
        help="make a scene from a folder of per-segment .ply / .pcd files",
        description="One point-cloud file per segment, named after it (world frame, metres); "
        "an optional kinds.json {name: object|environment} gives the scene its kinds.",
    )
    ply.add_argument("folder", help="folder of <segment name>.ply / .pcd files")
    ply.add_argument("--out", required=True, help="scene .npz to write")
    ply.set_defaults(handler=run_scene_from_ply)

    export = scene_sub.add_parser(
        "export", help="write a scene as one PLY per segment (for MeshLab, CloudCompare)"
    )
    export.add_argument("scene", help="scene .npz file")
    export.add_argument("--ply", required=True, help="folder to write <segment>.ply files into")
    export.set_defaults(handler=run_scene_export)


def run_scene_new(args: argparse.Namespace) -> int:
    from neurosym.sim.scenes import generate_world, observe

    check_outputs([], {"--out": args.out})
    with generate_world(args.env, args.seed, args.split, args.objects) as world:
        scene, labels = observe(world)
    save_scene(scene, args.out)
    hidden = ", ".join(labels.hidden()) or "none"
    print(
        f"wrote {args.out}: {args.env}, {scene.num_segments} segments "
        f"({', '.join(scene.names)}); unobserved: {hidden}"
    )
    return 0


def _summary(scene: Scene) -> str:
    """One line: totals, then each segment with its point count."""
    counts = ", ".join(f"{n} ({c})" for n, c in zip(scene.names, scene.point_counts, strict=True))
    kinds = "with kinds" if scene.kind is not None else "no kinds"
    return f"{len(scene.points)} points, {scene.num_segments} segments, {kinds}: {counts}"


def run_scene_from_rgbd(args: argparse.Namespace) -> int:
    from neurosym.sensors.cleaning import Cleaning
    from neurosym.sensors.rgbd import load_frame, read_names, scene_from_frame

    if args.voxel is not None and not args.voxel > 0:
        raise NeurosymError(f"--voxel must be a positive size in metres, got {args.voxel}.")
    inputs = [args.depth, args.mask, args.intrinsics, args.extrinsics, args.names, args.rgb]
    check_outputs(inputs, {"--out": args.out})
    frame = load_frame(
        args.depth, args.mask, args.intrinsics, args.extrinsics, args.rgb, args.depth_scale
    )
    names = read_names(args.names) if args.names else None
    cleaning = Cleaning(voxel=args.voxel)
    if args.keep_outliers:
        cleaning = replace(cleaning, neighbours=0)
    scene, report = scene_from_frame(frame, names, cleaning, where=args.mask)
    for line in report:
        print(f"neurosym scene from-rgbd: {line}", file=sys.stderr)
    if args.extrinsics is None:
        print(
            "neurosym scene from-rgbd: warning: no --extrinsics, so the points stay in the "
            "camera frame (z forward, y down); relations assume a z-up world frame.",
            file=sys.stderr,
        )
    save_scene(scene, args.out)
    print(f"wrote {args.out}: {_summary(scene)}")
    return 0


def run_scene_from_ply(args: argparse.Namespace) -> int:
    from neurosym.sensors.ply import scene_from_ply

    check_outputs([args.folder], {"--out": args.out})
    scene = scene_from_ply(args.folder)
    save_scene(scene, args.out)
    print(f"wrote {args.out}: {_summary(scene)}")
    return 0


def run_scene_export(args: argparse.Namespace) -> int:
    from neurosym.sensors.ply import export_ply

    check_outputs([args.scene], {}, folders={"--ply": args.ply})
    written, skipped = export_ply(load_scene(args.scene), args.ply)
    if skipped:
        print(
            f"neurosym scene export: no points, not written: {', '.join(skipped)}", file=sys.stderr
        )
    print(f"wrote {len(written)} files to {args.ply}")
    return 0
