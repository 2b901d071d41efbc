"""``plan.json``: DESIGN.md's plan format, written by the planner and read by executors.

A plan travels to programs that are not neurosym (a robot's controller), so
reading one checks it thoroughly against the scene and the domain and names
the step at fault; steps always refer to segments by name.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

from neurosym.atomic import write_text
from neurosym.errors import NeurosymError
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
        raise NeurosymError(f"{path}: a plan is a JSON object with a list 'steps' (DESIGN.md).")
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


def load_plan(path: str, domain: Domain, names: tuple[str, ...] | None = None) -> Plan:
    """Read plan.json; ``path:N`` keeps only the first N steps (for a robot loop)."""
    limit = None
    base = path
    if ":" in os.path.basename(path):
        base, _, tail = path.rpartition(":")
        if not tail.isdigit():
            raise NeurosymError(f"{path}: expected PLAN.json or PLAN.json:STEPS with a number.")
        limit = int(tail)
    try:
        with open(base, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as exc:
        raise NeurosymError(f"{base}: cannot read the plan ({exc.strerror}).") from None
    except json.JSONDecodeError as exc:
        raise NeurosymError(f"{base}: not JSON (line {exc.lineno}: {exc.msg}).") from None
    plan = parse_plan(data, base, domain, names)
    if limit is not None:
        plan = Plan(plan.goal, plan.found, plan.steps[:limit], plan.stats)
    return plan
