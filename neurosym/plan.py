"""``plan.json`` (docs/formats.md), written by the planner and read by executors.

A plan travels to programs that are not neurosym (a robot's controller), so
reading one checks it thoroughly against the scene and the domain and names
the step at fault; steps always refer to segments by name.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field

from neurosym.atomic import write_text
from neurosym.errors import NeurosymError
from neurosym.jsonfile import read_json
from neurosym.lang.domain import Domain


@dataclass(frozen=True)
class PlanStep:
    skill: str
    object: str
    params: dict[str, float]
    support: str | None = None
    predicted: dict[str, float] = field(default_factory=dict)

    def as_json(self) -> dict:
        out: dict = {"skill": self.skill, "object": self.object}
        if self.support is not None:
            out["support"] = self.support
        out["params"] = {k: round(float(v), 5) for k, v in self.params.items()}
        out["predicted"] = {k: round(float(v), 4) for k, v in self.predicted.items()}
        return out


@dataclass(frozen=True)
class StepOutcome:
    """What an executor reports of one step: did it complete, and if not, why.

    Here, beside the step, so that executors (the simulator, a robot) and the
    closed loop share it without importing each other.
    """

    ok: bool
    reason: str = ""


@dataclass(frozen=True)
class Plan:
    goal: str
    found: bool
    steps: tuple[PlanStep, ...]
    stats: dict = field(default_factory=dict)

    def as_json(self) -> dict:
        return {
            "goal": self.goal,
            "found": self.found,
            "steps": [s.as_json() for s in self.steps],
            "stats": self.stats,
        }

    def to_json(self) -> str:
        """The plan as the text of a plan.json file."""
        return json.dumps(self.as_json(), indent=2) + "\n"

    def save(self, path: str | os.PathLike) -> None:
        """Write plan.json atomically (a reader never sees half a plan)."""
        write_text(path, self.to_json())


def save_plan(plan: Plan, path: str | os.PathLike) -> None:
    plan.save(path)


def _step_error(path: str, k: int, message: str) -> NeurosymError:
    return NeurosymError(f"{path}: step {k + 1}: {message}")


def parse_plan(
    data: object, path: str, domain: Domain, names: tuple[str, ...] | None = None
) -> Plan:
    """Validate a decoded plan.json against the domain (and the scene's names)."""
    if not isinstance(data, dict) or not isinstance(data.get("steps"), list):
        raise NeurosymError(
            f"{path}: a plan is a JSON object with a list 'steps' (docs/formats.md, plan.json)."
        )
    steps = []
    for k, raw in enumerate(data["steps"]):
        if not isinstance(raw, dict):
            raise _step_error(path, k, "expected an object with 'skill', 'object' and 'params'.")
        skill_name = raw.get("skill")
        if skill_name not in domain.skills:
            known = ", ".join(sorted(domain.skills))
            raise _step_error(path, k, f"unknown skill {skill_name!r}; the domain has {known}.")
        skill = domain.skills[skill_name]
        obj, support = raw.get("object"), raw.get("support")
        for role, name in (("object", obj), ("support", support)):
            if name is None and role == "support":
                continue
            if not isinstance(name, str) or (names is not None and name not in names):
                listed = "" if names is None else f"; the scene has {', '.join(names)}"
                raise _step_error(path, k, f"unknown {role} {name!r}{listed}.")
        params = raw.get("params")
        if not isinstance(params, dict) or set(params) != set(skill.param_names):
            expected = ", ".join(skill.param_names)
            raise _step_error(path, k, f"{skill_name} needs params {{{expected}}}, got {params!r}.")
        low, high = skill.bounds
        for i, pname in enumerate(skill.param_names):
            v = params[pname]
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise _step_error(path, k, f"parameter {pname} must be a finite number, got {v!r}.")
            if not low[i] <= v <= high[i]:
                raise _step_error(
                    path,
                    k,
                    f"parameter {pname}={v} is outside the domain's bounds [{low[i]}, {high[i]}].",
                )
        predicted = raw.get("predicted", {})
        steps.append(
            PlanStep(
                skill_name,
                obj,
                {p: float(params[p]) for p in skill.param_names},
                support,
                dict(predicted) if isinstance(predicted, dict) else {},
            )
        )
    stats = data.get("stats", {})
    return Plan(
        str(data.get("goal", "")),
        bool(data.get("found", True)),
        tuple(steps),
        stats if isinstance(stats, dict) else {},
    )


def plan_file(path: str) -> str:
    """The file of ``PLAN.json[:STEPS]``."""
    return path.rpartition(":")[0] if ":" in os.path.basename(path) else path


def load_plan(path: str, domain: Domain, names: tuple[str, ...] | None = None) -> Plan:
    """Read plan.json; ``path:N`` keeps only the first N steps (for a robot loop).

    N past the plan's end is an error: the caller believes steps ran that the
    plan does not have.
    """
    limit = None
    base = plan_file(path)
    if base != path:
        tail = path[len(base) + 1 :]
        if not re.fullmatch(r"[0-9]+", tail):
            raise NeurosymError(f"{path}: expected PLAN.json or PLAN.json:STEPS with a number.")
        limit = int(tail) if len(tail) <= 18 else math.inf  # any longer is past every plan
    plan = parse_plan(read_json(base, "plan"), base, domain, names)
    if limit is not None:
        if limit > len(plan.steps):
            raise NeurosymError(
                f"{path}: asks for {tail} steps but the plan has {len(plan.steps)}; "
                f"STEPS is at most {len(plan.steps)}."
            )
        plan = Plan(plan.goal, plan.found, plan.steps[:limit], plan.stats)
    return plan
