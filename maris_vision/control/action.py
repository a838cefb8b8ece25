"""An action: a named list of priority levels of objectives, with the gripper command it holds."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from maris_vision.control.objective import Objective
from maris_vision.errors import MarisError

Gripper = Literal["open", "close"]


@dataclass
class Action:
    """Priority levels (highest first) of objectives; `gripper` is commanded while the action runs.

    `aim_above_goal_m`: how far above the grasp goal (world z) the objectives aim while the action
    runs (the approach aims above the goal, so the open hand then descends onto it).
    """

    name: str
    levels: list[list[Objective]]
    gripper: Gripper = "open"
    aim_above_goal_m: float = 0.0

    def __post_init__(self) -> None:
        names = [o.name for o in self.objectives]
        if len(set(names)) != len(names):
            raise MarisError(f"action {self.name!r} lists an objective twice: {names}")

    @property
    def objectives(self) -> list[Objective]:
        """Every objective of the action, in priority order."""
        return [o for level in self.levels for o in level]


def unified_hierarchy(actions: list[Action]) -> list[list[Objective]]:
    """One priority order holding every action's objectives (Simetti & Casalino's unified hierarchy).

    Objectives sharing a level in any action share a level here; a level of an action precedes its
    next levels. The result is a topological order of those constraints (ties: first appearance), so
    every action is a subset of it with its own priorities kept, and an action change only ramps
    activations: the structure of the problem never jumps.
    """
    objectives: dict[str, Objective] = {}
    parent: dict[str, str] = {}

    def find(n: str) -> str:
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    for action in actions:
        for o in action.objectives:
            if objectives.setdefault(o.name, o) is not o:
                raise MarisError(f"two different objectives are named {o.name!r}")
            parent.setdefault(o.name, o.name)
        for level in action.levels:
            for o in level[1:]:
                parent[find(o.name)] = find(level[0].name)
    order = list(dict.fromkeys(find(n) for n in objectives))  # groups by first appearance
    before: dict[str, set[str]] = {g: set() for g in order}
    for action in actions:
        groups = [find(level[0].name) for level in action.levels if level]
        for i, g in enumerate(groups):
            for h in groups[i + 1 :]:
                if g == h:
                    raise MarisError(f"action {action.name!r} puts objectives of one level on two levels")
                before[h].add(g)
    ranked: list[str] = []
    while len(ranked) < len(order):
        ready = [g for g in order if g not in ranked and before[g] <= set(ranked)]
        if not ready:
            raise MarisError("the actions' priorities contradict each other (a cycle)")
        ranked.append(ready[0])
    return [[objectives[n] for n in objectives if find(n) == g] for g in ranked]
