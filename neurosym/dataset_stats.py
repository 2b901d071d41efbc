"""``neurosym dataset stats``: what a transition dataset holds, before training on it.

Base rates tell whether a relation head will see enough positives; step
success and occlusion counts tell whether the collector's mix is what it
claims to be.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from neurosym.errors import NeurosymError


def dataset_stats(folder: str | os.PathLike) -> dict:
    root = Path(folder)
    try:
        manifest = json.loads((root / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise NeurosymError(f"{root}: not a readable transition dataset ({exc}).") from None
    relations, envs = manifest["relations"], manifest["envs"]
    skills = list(manifest["skills"])
    positives = np.zeros(len(relations))
    pairs = 0
    per_env = {e: {"episodes": 0, "transitions": 0} for e in envs}
    per_skill = {s: {"steps": 0, "ok": 0} for s in skills}
    occluded = heldout = episodes = transitions = 0
    object_views = object_seen = changed = 0
    for name in manifest["shards"]:
        try:
            with np.load(root / name, allow_pickle=False) as z:
                rel, valid, movable = z["relations"], z["valid"], z["movable"]
                observed, env, skill = z["observed"], z["env"], z["skill"]
                step_ok, occ, held = z["step_ok"], z["occluded"], z["heldout"]
        except (OSError, ValueError, KeyError) as exc:
            raise NeurosymError(f"{root / name}: unreadable shard ({exc}).") from None
        e, k1 = rel.shape[:2]
        episodes += e
        transitions += e * (k1 - 1)
        pair_ok = valid[:, :, None] & valid[:, None, :] & ~np.eye(valid.shape[1], dtype=bool)
        positives += (rel & pair_ok[:, None, :, :, None]).sum(axis=(0, 1, 2, 3))
        pairs += int(pair_ok.sum()) * k1
        changed += int(np.any(rel[:, 1:] != rel[:, :-1], axis=(2, 3, 4)).sum())
        for i in range(e):
            per_env[envs[env[i]]]["episodes"] += 1
            per_env[envs[env[i]]]["transitions"] += k1 - 1
        for s_index, s in enumerate(skills):
            mine = skill == s_index
            per_skill[s]["steps"] += int(mine.sum())
            per_skill[s]["ok"] += int((mine & step_ok).sum())
        occluded += int(occ.sum())
        heldout += int(held.sum())
        objects = (valid & movable)[:, None, :]
        object_views += int(np.broadcast_to(objects, observed.shape).sum())
        object_seen += int((observed & objects).sum())
    return {
        "episodes": episodes,
        "transitions": transitions,
        "heldout_episodes": heldout,
        "per_env": per_env,
        "per_skill": per_skill,
        "transitions_changing_relations": changed,
        "occlusion_events": occluded,
        "objects_observed_fraction": object_seen / max(object_views, 1),
        "relation_base_rates": {r: positives[i] / max(pairs, 1) for i, r in enumerate(relations)},
    }


def format_stats(stats: dict) -> str:
    lines = [
        f"episodes {stats['episodes']} ({stats['heldout_episodes']} with held-out objects), "
        f"transitions {stats['transitions']}",
        f"transitions that changed some relation: {stats['transitions_changing_relations']}",
        f"occlusion events: {stats['occlusion_events']}; objects observed in "
        f"{100 * stats['objects_observed_fraction']:.1f}% of views",
        "per environment: "
        + ", ".join(
            f"{e} {v['episodes']} episodes / {v['transitions']} transitions"
            for e, v in stats["per_env"].items()
        ),
        "per skill: "
        + ", ".join(
            f"{s} {v['steps']} ({100 * v['ok'] / max(v['steps'], 1):.0f}% completed)"
            for s, v in stats["per_skill"].items()
        ),
        "relation base rates (positive share of ordered pairs):",
    ]
    lines += [f"  {r:<8} {100 * p:6.2f}%" for r, p in stats["relation_base_rates"].items()]
    return "\n".join(lines)
