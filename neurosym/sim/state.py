"""The ``sim`` record: everything needed to rebuild a world exactly, as JSON.

A scene written by the simulator carries this record under its ``sim`` key,
so a dataset can be re-rendered, re-labelled or continued from any
observation.  Scene files come from outside, so the record is checked field
by field and every problem names the field (``objects[2].size``); mesh
geometry is referenced by library key, never by path.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from typing import Any

from neurosym.scene import NAME_PATTERN
from neurosym.sim.camera import CameraSpec
from neurosym.sim.errors import SimStateError
from neurosym.sim.furniture import FAMILIES, BoxPiece, PartSpec, Surface
from neurosym.sim.objects import MESHES, SHAPES, SPLITS, ObjectSpec

SIM_FORMAT = "neurosym.sim/1"
#: ``family`` of a world assembled by hand rather than by a family sampler.
CUSTOM_FAMILY = "custom"
MAX_PARTS = 32
MAX_PIECES = 16
MAX_SURFACES = 8
MAX_OBJECTS = 64
#: Any coordinate in a record beyond this (metres) is a corrupt record, not a world.
MAX_COORD = 20.0


@dataclass(frozen=True)
class SimState:
    """A world's recreation record: furniture, objects (with poses), camera, seed."""

    family: str
    seed: int
    split: str
    parts: tuple[PartSpec, ...]
    objects: tuple[ObjectSpec, ...]
    camera: CameraSpec

    def to_dict(self) -> dict[str, Any]:
        """The record; a part's ``yaw`` and ``components`` (and a surface's ``yaw``) only where
        they are not the defaults, so that records of unturned furniture stay as they were."""
        data = {"format": SIM_FORMAT, **asdict(self)}
        for part in data["parts"]:
            for key, default in (("yaw", 0.0), ("components", ())):
                if part[key] == default:
                    del part[key]
            for surface in part["surfaces"]:
                if surface["yaw"] == 0.0:
                    del surface["yaw"]
        return data

    def to_json(self) -> str:
        """Compact, key-sorted JSON; floats round-trip exactly (``repr``)."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> SimState:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SimStateError(f"sim record: not valid JSON ({exc}).") from None
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: Any) -> SimState:
        return _Reader().state(data)


class _Reader:
    """Checks a decoded record; each method names the offending field."""

    def fail(self, where: str, what: str) -> SimStateError:
        return SimStateError(f"sim record: field '{where}' {what}.")

    def mapping(self, data: Any, where: str, keys: tuple[str, ...]) -> dict[str, Any]:
        if not isinstance(data, dict):
            raise self.fail(where, f"must be an object, got {type(data).__name__}")
        missing = [k for k in keys if k not in data]
        if missing:
            raise self.fail(where, f"lacks {', '.join(repr(k) for k in missing)}")
        return data

    def items(self, data: Any, where: str, most: int, least: int = 0) -> list[Any]:
        if not isinstance(data, (list, tuple)) or not least <= len(data) <= most:
            raise self.fail(where, f"must be a list of {least} to {most} entries")
        return data

    def number(self, data: Any, where: str, lo: float, hi: float) -> float:
        if isinstance(data, bool) or not isinstance(data, (int, float)) or not math.isfinite(data):
            raise self.fail(where, f"must be a finite number, got {data!r}")
        if not lo <= data <= hi:
            raise self.fail(where, f"is {data}, outside [{lo}, {hi}]")
        return float(data)

    def integer(self, data: Any, where: str, lo: int, hi: int) -> int:
        if isinstance(data, bool) or not isinstance(data, int) or not lo <= data <= hi:
            raise self.fail(where, f"must be an integer in [{lo}, {hi}], got {data!r}")
        return data

    def vector(self, data: Any, where: str, n: int, lo: float, hi: float) -> tuple[float, ...]:
        if not isinstance(data, (list, tuple)) or len(data) != n:
            raise self.fail(where, f"must be a list of {n} numbers, got {data!r}")
        return tuple(self.number(x, f"{where}[{i}]", lo, hi) for i, x in enumerate(data))

    def word(self, data: Any, where: str, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(data, str) or not NAME_PATTERN.match(data):
            raise self.fail(where, f"must be an identifier, got {data!r}")
        if choices is not None and data not in choices:
            raise self.fail(where, f"is {data!r}; expected one of {', '.join(choices)}")
        return data

    def state(self, data: Any) -> SimState:
        keys = ("format", "family", "seed", "split", "parts", "objects", "camera")
        d = self.mapping(data, "<record>", keys)
        if d["format"] != SIM_FORMAT:
            raise self.fail("format", f"is {d['format']!r}; this neurosym reads {SIM_FORMAT!r}")
        family = self.word(d["family"], "family", FAMILIES + (CUSTOM_FAMILY,))
        seed = self.integer(d["seed"], "seed", 0, 2**63 - 1)
        split = self.word(d["split"], "split", SPLITS)
        parts = tuple(
            self.part(x, f"parts[{i}]")
            for i, x in enumerate(self.items(d["parts"], "parts", MAX_PARTS))
        )
        objects = tuple(
            self.object(x, f"objects[{i}]")
            for i, x in enumerate(self.items(d["objects"], "objects", MAX_OBJECTS))
        )
        seen: dict[str, str] = {}
        for kind, specs in (("parts", parts), ("objects", objects)):
            for i, spec in enumerate(specs):
                if spec.name in seen:
                    raise self.fail(
                        f"{kind}[{i}].name", f"repeats {spec.name!r} (also {seen[spec.name]})"
                    )
                seen[spec.name] = f"{kind}[{i}]"
        return SimState(family, seed, split, parts, objects, self.camera(d["camera"], "camera"))

    def part(self, data: Any, where: str) -> PartSpec:
        d = self.mapping(data, where, ("name", "type", "position", "pieces", "colour", "surfaces"))
        pieces = []
        for i, x in enumerate(self.items(d["pieces"], f"{where}.pieces", MAX_PIECES, 1)):
            w = f"{where}.pieces[{i}]"
            px = self.mapping(x, w, ("half_extents", "offset"))
            pieces.append(
                BoxPiece(
                    self.vector(px["half_extents"], f"{w}.half_extents", 3, 1e-4, 5.0),
                    self.vector(px["offset"], f"{w}.offset", 3, -MAX_COORD, MAX_COORD),
                )
            )
        surfaces = []
        for i, x in enumerate(self.items(d["surfaces"], f"{where}.surfaces", MAX_SURFACES)):
            w = f"{where}.surfaces[{i}]"
            sx = self.mapping(x, w, ("lo", "hi", "z", "max_height", "container"))
            if not isinstance(sx["container"], bool):
                raise self.fail(f"{w}.container", "must be true or false")
            surfaces.append(
                Surface(
                    self.vector(sx["lo"], f"{w}.lo", 2, -MAX_COORD, MAX_COORD),
                    self.vector(sx["hi"], f"{w}.hi", 2, -MAX_COORD, MAX_COORD),
                    self.number(sx["z"], f"{w}.z", -MAX_COORD, MAX_COORD),
                    self.number(sx["max_height"], f"{w}.max_height", 0.0, 5.0),
                    sx["container"],
                    self.number(sx.get("yaw", 0.0), f"{w}.yaw", -math.pi, math.pi),
                )
            )
        return PartSpec(
            self.word(d["name"], f"{where}.name"),
            self.word(d["type"], f"{where}.type"),
            self.vector(d["position"], f"{where}.position", 3, -MAX_COORD, MAX_COORD),
            tuple(pieces),
            self.vector(d["colour"], f"{where}.colour", 4, 0.0, 1.0),
            tuple(surfaces),
            self.number(d.get("yaw", 0.0), f"{where}.yaw", -math.pi, math.pi),
            self.components(d.get("components", ()), f"{where}.components", len(pieces)),
        )

    def components(self, data: Any, where: str, pieces: int) -> tuple[tuple[int, ...], ...]:
        """Groups of piece indices: each piece in exactly one group (or no groups at all)."""
        groups = tuple(
            tuple(self.integer(k, f"{where}[{i}][{j}]", 0, pieces - 1) for j, k in enumerate(g))
            for i, g in enumerate(self.items(data, where, MAX_PIECES))
            if self.items(g, f"{where}[{i}]", MAX_PIECES, 1)
        )
        flat = sorted(k for g in groups for k in g)
        if groups and flat != list(range(pieces)):
            raise self.fail(where, f"must put each of the {pieces} pieces in exactly one group")
        return groups

    def object(self, data: Any, where: str) -> ObjectSpec:
        keys = (
            "name",
            "shape",
            "size",
            "mass",
            "friction",
            "colour",
            "split",
            "position",
            "orientation",
            "mesh",
            "scale",
        )
        d = self.mapping(data, where, keys)
        shape = self.word(d["shape"], f"{where}.shape", SHAPES)
        mesh = scale = None
        if shape == "mesh":
            mesh = self.word(d["mesh"], f"{where}.mesh", tuple(MESHES))
            scale = self.number(d["scale"], f"{where}.scale", 1e-4, 100.0)
        elif d["mesh"] is not None or d["scale"] is not None:
            raise self.fail(where, f"is a {shape} but names a mesh or scale")
        quat = self.vector(d["orientation"], f"{where}.orientation", 4, -1.0, 1.0)
        if abs(math.sqrt(sum(q * q for q in quat)) - 1.0) > 1e-3:
            raise self.fail(f"{where}.orientation", f"is {list(quat)}, not a unit quaternion")
        return ObjectSpec(
            self.word(d["name"], f"{where}.name"),
            shape,
            self.vector(d["size"], f"{where}.size", 3, 0.002, 1.0),
            self.number(d["mass"], f"{where}.mass", 1e-3, 50.0),
            self.number(d["friction"], f"{where}.friction", 0.0, 5.0),
            self.vector(d["colour"], f"{where}.colour", 4, 0.0, 1.0),
            self.word(d["split"], f"{where}.split", ("train", "heldout")),
            self.vector(d["position"], f"{where}.position", 3, -MAX_COORD, MAX_COORD),
            quat,
            mesh,
            scale,
        )

    def camera(self, data: Any, where: str) -> CameraSpec:
        keys = ("eye", "target", "up", "fov", "width", "height", "near", "far")
        d = self.mapping(data, where, keys)
        near = self.number(d["near"], f"{where}.near", 1e-4, 10.0)
        cam = CameraSpec(
            self.vector(d["eye"], f"{where}.eye", 3, -MAX_COORD, MAX_COORD),
            self.vector(d["target"], f"{where}.target", 3, -MAX_COORD, MAX_COORD),
            self.vector(d["up"], f"{where}.up", 3, -1.0, 1.0),
            self.number(d["fov"], f"{where}.fov", 1.0, 170.0),
            self.integer(d["width"], f"{where}.width", 8, 2048),
            self.integer(d["height"], f"{where}.height", 8, 2048),
            near,
            self.number(d["far"], f"{where}.far", near * 1.01, 100.0),
        )
        if cam.eye == cam.target:
            raise self.fail(f"{where}.target", "equals the eye, so the camera looks nowhere")
        return cam
