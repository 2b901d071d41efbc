"""The object memory: what the robot last saw of every segment, moved by predicted dynamics.

A camera loses objects all the time: pushed behind a taller one, slid under
a shelf layer, put at the back of a drawer.  The planner must still be able
to name them in goals, predict relations with them and act on them.  As in
the eRDTransformer paper, a segment that vanishes keeps its last observed
points, and every executed action moves them by the translation the
successor predicts for that segment; the encoder then sees the moved points
as an ordinary segment.

Names carry identity (a tracker's job, docs/formats.md): a name listed in an
observation without points is *unobserved* and remembered; a name no longer
listed at all was renamed away by the tracker and is forgotten, so that the
object is not planned with twice under two names.  A name never observed
has nothing to remember and is not in the memory.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.plan import PlanStep
from neurosym.scene import Scene

#: Colour given to remembered points of a segment whose colour was never observed.
UNKNOWN_RGB = (128, 128, 128)


def describe_step(step: PlanStep) -> str:
    """A plan step on one line, as the memory records the actions an object missed."""
    params = ", ".join(f"{k}={v:+.3f}" for k, v in step.params.items())
    onto = f" -> {step.support}" if step.support else ""
    return f"{step.skill}({step.object}{onto}; {params})"


@dataclass(frozen=True)
class Remembered:
    """One segment as last observed, and the motion predicted for it since.

    ``points`` (M, 3) are world-frame points of the last view that showed the
    segment, ``rgb`` their colours (None where that view had none), ``centre``
    the centre of their box then, and ``motion`` the translation the
    successor predicted over the executed actions since (``missed`` describes
    them).  ``kind`` and ``type`` are "" where no observation said.
    """

    name: str
    points: np.ndarray
    rgb: np.ndarray | None
    kind: str
    type: str
    centre: np.ndarray
    motion: np.ndarray
    last_seen: int
    missed: tuple[str, ...] = ()

    @property
    def predicted_centre(self) -> np.ndarray:
        """Where the memory believes the segment's box centre is now."""
        return self.centre + self.motion

    @property
    def predicted_points(self) -> np.ndarray:
        """The last observed points moved by the predicted motion (float32)."""
        return (self.points + self.motion).astype(np.float32)


@dataclass
class ObjectMemory:
    """Every segment ever observed, keyed by name; see the module docstring.

    ``step`` counts the observations taken in; ``order`` is the names order of
    the latest one (augmented scenes keep it); ``last_input`` identifies the
    latest update so that a command run twice does not apply it twice.
    """

    entries: dict[str, Remembered] = field(default_factory=dict)
    step: int = 0
    order: tuple[str, ...] = ()
    last_input: str = ""

    def __contains__(self, name: object) -> bool:
        return name in self.entries

    def __len__(self) -> int:
        return len(self.entries)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.entries)

    def entry(self, name: str) -> Remembered:
        """The remembered segment ``name``; a name never observed cannot be looked up."""
        if name not in self.entries:
            known = ", ".join(self.entries) or "nothing yet"
            raise NeurosymError(
                f"the object memory has never observed '{name}', so it has no points or pose "
                f"for it; it remembers {known}."
            )
        return self.entries[name]

    def already_took_in(self, executed: Sequence[PlanStep], observation: Scene) -> bool:
        """Whether the latest update had exactly this input (a command run twice)."""
        return bool(self.last_input) and self.last_input == input_digest(executed, observation)

    def unobserved(self) -> tuple[str, ...]:
        """Remembered segments the latest observation did not show."""
        return tuple(n for n, e in self.entries.items() if e.last_seen < self.step)

    def update(
        self,
        executed: Sequence[PlanStep],
        pose_change: Mapping[str, np.ndarray],
        observation: Scene,
        failed: Sequence[str] = (),
    ) -> None:
        """Take in the actions executed since the last update and the observation after them.

        ``pose_change`` maps names to the translation (3,) the successor
        predicts over all of ``executed`` (see
        :func:`neurosym.memory.motion.predicted_motion`); names it lacks are
        predicted not to move.  Segments the observation shows are refreshed
        (points, pose, motion reset); remembered ones it lists without points
        keep their points and add the predicted motion; remembered ones it no
        longer lists are dropped.  ``failed`` names the objects of executed
        steps that failed: the prediction was for the step working, and an
        object that fell or stuck on its way is wherever physics left it, so
        one the observation does not show is forgotten rather than believed
        at the step's target.
        """
        moves: dict[str, np.ndarray] = {}
        for name, change in pose_change.items():
            delta = np.asarray(change, dtype=np.float64)
            if delta.shape != (3,) or not np.isfinite(delta).all():
                raise NeurosymError(
                    f"the predicted pose change of '{name}' must be 3 finite numbers (dx, dy, dz "
                    f"in metres), got {np.asarray(change).tolist()!r}."
                )
            moves[name] = delta
        actions = tuple(describe_step(s) for s in executed)
        self.step += 1
        self.last_input = input_digest(executed, observation)
        listed = set(observation.names)
        kept: dict[str, Remembered] = {}
        for name, e in self.entries.items():
            if name not in listed:
                continue  # renamed away by the tracker: forget, never plan with it twice
            if name in failed:
                continue  # seen again below, or lost where a step on it failed
            motion = e.motion + moves.get(name, np.zeros(3))
            kept[name] = replace(e, motion=motion, missed=e.missed + actions)
        boxes = observation.boxes()
        seen = observation.observed
        for i, name in enumerate(observation.names):
            if not seen[i]:
                continue
            old = kept.get(name)
            mask = observation.segment == i
            kept[name] = Remembered(
                name=name,
                points=np.array(observation.points[mask], np.float32),
                rgb=None if observation.rgb is None else np.array(observation.rgb[mask], np.uint8),
                kind=_said(observation.kind, i, old.kind if old else ""),
                type=_said(observation.types, i, old.type if old else ""),
                centre=boxes.centre[i].astype(np.float64),
                motion=np.zeros(3),
                last_seen=self.step,
            )
        # Keep first-seen order for segments seen before, then the newcomers.
        self.entries = {n: kept[n] for n in [*self.entries, *kept] if n in kept}
        self.order = tuple(observation.names)

    def augment(self, scene: Scene) -> Scene:
        """``scene`` with every remembered segment it does not show filled in.

        Segments the scene shows keep their points; remembered segments listed
        without points get their predicted points; remembered segments the
        scene does not list are appended after its own names.  A planner,
        an encoder and the goal compiler then treat them as ordinary segments.
        The ``remembered`` key lists the names filled in from memory.
        """
        names = list(scene.names)
        names += [n for n in self.entries if n not in scene.names]
        seen = np.zeros(len(names), bool)
        seen[: scene.num_segments] = scene.observed
        points, segment, rgb = [scene.points], [scene.segment], [scene.rgb]
        filled = []
        for i, name in enumerate(names):
            if seen[i] or name not in self.entries:
                continue
            e = self.entries[name]
            filled.append(name)
            points.append(e.predicted_points)
            segment.append(np.full(len(e.points), i, np.int32))
            colour = e.rgb if e.rgb is not None else np.tile(UNKNOWN_RGB, (len(e.points), 1))
            rgb.append(colour.astype(np.uint8))
        extra = dict(scene.extra)
        extra["remembered"] = np.array(filled, dtype=np.str_)
        appended = names[scene.num_segments :]
        # A remembered segment whose kind no view said is taken for an object:
        # parts of the environment do not wander out of the memory's sight.
        return Scene(
            points=np.concatenate(points).astype(np.float32),
            segment=np.concatenate(segment).astype(np.int32),
            names=tuple(names),
            rgb=None if scene.rgb is None else np.concatenate(rgb),
            kind=_extend(scene.kind, [self.entries[n].kind or "object" for n in appended]),
            types=_extend(scene.types, [self.entries[n].type for n in appended]),
            extra=extra,
            path=scene.path,
        )

    def belief(self) -> Scene:
        """Everything remembered, where it is believed to be now, as one scene.

        This is the state the executed actions started from: the successor
        predicts their motion on it.  Names follow the latest observation's
        order; ``kind`` is given only when every segment's kind is known.
        """
        names = [n for n in self.order if n in self.entries]
        names += [n for n in self.entries if n not in names]
        kinds = [self.entries[n].kind for n in names]
        types = [self.entries[n].type for n in names]
        empty = Scene(
            points=np.zeros((0, 3), np.float32),
            segment=np.zeros(0, np.int32),
            names=tuple(names),
            rgb=np.zeros((0, 3), np.uint8),
            kind=tuple(kinds) if all(kinds) else None,
            types=tuple(types) if any(types) else None,
        )
        scene = self.augment(empty)
        scene.extra.pop("remembered")
        return scene


def input_digest(executed: Sequence[PlanStep], observation: Scene) -> str:
    """A fingerprint of one update's input: the executed steps and the observation."""
    h = hashlib.sha256(json.dumps([s.as_json() for s in executed], sort_keys=True).encode())
    for array in (observation.points, observation.segment):
        h.update(np.ascontiguousarray(array).tobytes())
    h.update("\n".join(observation.names).encode())
    return h.hexdigest()


def _said(values: tuple[str, ...] | None, i: int, fallback: str) -> str:
    return values[i] if values is not None and values[i] else fallback


def _extend(values: tuple[str, ...] | None, more: list[str]) -> tuple[str, ...] | None:
    return None if values is None else (*values, *more)


def observed_only(scene: Scene) -> Scene:
    """``scene`` without the segments that have no points.

    The planner needs a box for every segment it may act on or place onto;
    a segment without points has none, so planning leaves it out.  Without
    a memory, this is how a hidden object is lost.
    """
    keep = np.flatnonzero(scene.observed)
    if len(keep) == scene.num_segments:
        return scene
    new_index = np.full(scene.num_segments, -1, np.int32)
    new_index[keep] = np.arange(len(keep), dtype=np.int32)
    pick = [int(i) for i in keep]
    return Scene(
        points=scene.points,
        segment=new_index[scene.segment],
        names=tuple(scene.names[i] for i in pick),
        rgb=scene.rgb,
        kind=None if scene.kind is None else tuple(scene.kind[i] for i in pick),
        types=None if scene.types is None else tuple(scene.types[i] for i in pick),
        extra=dict(scene.extra),
        path=scene.path,
    )
