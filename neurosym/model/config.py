"""The model's configuration: architecture, vocabulary (relations, skills) and sizes.

The vocabulary is plain data rather than a parsed domain so that a checkpoint
is self-describing: ``config.json`` alone says which relation each classifier
head means and how each skill's parameters are scaled, whoever wrote the
domain file.  The defaults are the shipped domain's two skills with bounds that suit a
table-top workspace; training replaces them with the dataset's manifest.

Sizes are chosen for a 2-core CPU: the default model decodes well over 10,000
successor states per second at batch 256 (``benchmarks/successor_throughput.py``).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields

from neurosym.errors import NeurosymError
from neurosym.relations import RELATIONS

ARCHITECTURES = ("erdt", "gnn")
#: Accepted range of every size.  A config.json comes with a downloaded checkpoint, so a
#: size is bounded before it is allocated: ``max_ids: 1e9`` would ask for an embedding of
#: a billion rows.  At the largest sizes a model has about 10^8 parameters (400 MB), 90
#: times the shipped one (width 128, 3 layers), far more than plans on a CPU in time.
SIZE_BOUNDS: dict[str, tuple[int, int]] = {
    "points_per_segment": (8, 4096),
    "max_ids": (2, 1024),
    "width": (1, 512),
    "id_dim": (1, 256),
    "point_width": (1, 512),
    "heads": (1, 16),
    "encoder_layers": (1, 8),
    "dynamics_layers": (1, 8),
    "ff_mult": (1, 4),
    "decoder_hidden": (1, 1024),
    "gnn_rounds": (1, 8),
}


def _is_name_tuple(value: object) -> bool:
    return isinstance(value, tuple) and all(isinstance(x, str) for x in value)


def _type_problems(config: ModelConfig) -> list[str]:
    """Fields of the wrong JSON type (``"width": "128"``, ``"max_ids": 1e9``)."""
    problems = []
    for name in SIZE_BOUNDS:
        value = getattr(config, name)
        if not isinstance(value, int) or isinstance(value, bool):
            problems.append(f"{name} is {value!r}, expected a whole number")
    if not isinstance(config.dropout, (int, float)) or isinstance(config.dropout, bool):
        problems.append(f"dropout is {config.dropout!r}, expected a number")
    for name in ("arch", "domain"):
        if not isinstance(getattr(config, name), str):
            problems.append(f"{name} is {getattr(config, name)!r}, expected a string")
    if not _is_name_tuple(config.relations) or not _is_name_tuple(config.support_skills):
        problems.append("relations and support_skills must be lists of names")
    if not all(isinstance(k, str) and _is_name_tuple(v) for k, v in config.skills.items()):
        problems.append("skills must map each skill name to a list of parameter names")
    return problems


def _default_skills() -> dict[str, tuple[str, ...]]:
    return {"pick_place": ("x", "y", "z"), "push": ("dx", "dy")}


def _default_low() -> dict[str, tuple[float, ...]]:
    return {"pick_place": (-0.5, 0.2, 0.0), "push": (-0.15, -0.15)}


def _default_high() -> dict[str, tuple[float, ...]]:
    return {"pick_place": (0.5, 1.0, 0.8), "push": (0.15, 0.15)}


@dataclass
class ModelConfig:
    """Everything needed to rebuild a model before loading its weights.

    ``skills`` maps each skill to its continuous parameter names, in the order
    of the dataset's ``params`` columns; ``param_low``/``param_high`` are the
    sampling bounds, used to scale parameters to [-1, 1].  Skills named in
    ``support_skills`` take a support segment as a second discrete argument.
    """

    arch: str = "erdt"
    domain: str = ""
    relations: tuple[str, ...] = RELATIONS
    skills: dict[str, tuple[str, ...]] = field(default_factory=_default_skills)
    param_low: dict[str, tuple[float, ...]] = field(default_factory=_default_low)
    param_high: dict[str, tuple[float, ...]] = field(default_factory=_default_high)
    support_skills: tuple[str, ...] = ("pick_place",)
    points_per_segment: int = 128
    #: Segment IDs are drawn from range(max_ids); it bounds the segments per scene.
    max_ids: int = 32
    width: int = 128
    id_dim: int = 32
    point_width: int = 128
    heads: int = 4
    encoder_layers: int = 3
    dynamics_layers: int = 2
    ff_mult: int = 2
    decoder_hidden: int = 64
    #: Message-passing rounds of the eRD-GNN baseline (encoder and each dynamics net).
    gnn_rounds: int = 3
    dropout: float = 0.0

    def __post_init__(self) -> None:
        self.relations = tuple(self.relations)
        self.support_skills = tuple(self.support_skills)
        self.skills = {k: tuple(v) for k, v in self.skills.items()}
        self.param_low = {k: tuple(float(x) for x in v) for k, v in self.param_low.items()}
        self.param_high = {k: tuple(float(x) for x in v) for k, v in self.param_high.items()}
        self.validate()

    def validate(self) -> None:
        problems = _type_problems(self)
        if problems:  # the checks below compute with these values
            raise NeurosymError("Invalid model configuration: " + "; ".join(problems) + ".")
        if self.arch not in ARCHITECTURES:
            problems.append(f"arch is {self.arch!r}, expected one of {', '.join(ARCHITECTURES)}")
        if not self.relations or len(set(self.relations)) != len(self.relations):
            problems.append(f"relations must be distinct names, at least one: {self.relations}")
        if not self.skills:
            problems.append("no skills are configured")
        for skill, names in self.skills.items():
            low, high = self.param_low.get(skill), self.param_high.get(skill)
            if low is None or high is None or len(low) != len(names) or len(high) != len(names):
                problems.append(
                    f"skill {skill!r} has parameters {list(names)} but bounds {low} .. {high}"
                )
            elif not all(math.isfinite(x) for x in (*low, *high)):
                problems.append(f"skill {skill!r} has a bound that is not a finite number")
            elif any(lo >= hi for lo, hi in zip(low, high, strict=True)):
                problems.append(f"skill {skill!r} has a lower bound not below its upper bound")
        unknown = [s for s in self.support_skills if s not in self.skills]
        if unknown:
            problems.append(f"support_skills names unknown skill(s) {unknown}")
        if self.heads > 0 and self.width % self.heads:
            problems.append(f"width {self.width} is not divisible by heads {self.heads}")
        for name, (low, high) in SIZE_BOUNDS.items():
            value = getattr(self, name)
            if not low <= value <= high:
                problems.append(f"{name} is {value}, expected {low} to {high}")
        if not 0.0 <= self.dropout < 1.0:
            problems.append(f"dropout is {self.dropout}, expected at least 0 and below 1")
        if problems:
            raise NeurosymError("Invalid model configuration: " + "; ".join(problems) + ".")

    def to_dict(self) -> dict:
        data = asdict(self)
        data["relations"] = list(self.relations)
        return data

    @classmethod
    def from_dict(cls, data: dict) -> ModelConfig:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise NeurosymError(f"Model configuration has unknown field(s) {unknown}.")
        try:
            return cls(**data)
        except (TypeError, ValueError, AttributeError) as exc:
            raise NeurosymError(f"Model configuration is malformed ({exc}).") from None

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_json(cls, text: str) -> ModelConfig:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise NeurosymError(f"Model configuration is not valid JSON ({exc}).") from None
        if not isinstance(data, dict):
            raise NeurosymError("Model configuration must be a JSON object.")
        return cls.from_dict(data)
