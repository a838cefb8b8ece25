"""`make bench` section for the task-priority controller: TPC solves per second on one core.

Measured on the grasp mission's full approach stack (five levels, every objective evaluated) at a
typical configuration: 3 s into an approach of a pipe on the floor, when several inequality
objectives are in their transition zones. One "solve" is a whole control tick as the simulation
runs it: a fresh `ControlState` (forward kinematics and Jacobians), every objective, the unified
algorithm and the velocity limits. The solver alone is timed too.
"""

from __future__ import annotations

import logging
import os
import platform

import numpy as np

from maris_vision.bench.report import command, machine_description
from maris_vision.bench.timing import time_calls
from maris_vision.control.mission import Mission, grasp_mission
from maris_vision.control.system import ControlState, integrate
from maris_vision.geometry import make_T, rotation_about_axis
from maris_vision.robot import UVMSModel

log = logging.getLogger(__name__)

TARGET_SOLVES_PER_S = 1000.0
_DT = 0.05
# A pipe lying on the floor 2.6 m ahead, across the view; the vehicle 1.3 m above the floor.
_PIPE = make_T(rotation_about_axis([0.0, 0.0, 1.0], np.deg2rad(70.0)), [2.6, 0.3, 0.08])
_ARM = {"j1": 0.0, "j2": 0.55, "j3": 0.0, "j4": 0.85, "j5": 0.0, "j6": 0.35, "j7": 0.0}


def _typical(robot: UVMSModel) -> tuple[Mission, ControlState]:
    """The grasp mission 3 s into an approach (kinematic integration at 20 Hz) and the state there."""
    q = robot.q_from_state(make_T(np.eye(3), [0.0, 0.0, 1.3]), _ARM)
    y = -_PIPE[:3, 0]  # the half turn of the pipe nearer the hand's start orientation
    R_goal = np.column_stack([np.cross(y, [0.0, 0.0, -1.0]), y, [0.0, 0.0, -1.0]])
    goal = make_T(R_goal, _PIPE[:3, 3])
    mission = grasp_mission(robot)
    for _ in range(int(3.0 / _DT)):
        out = mission.step(ControlState(robot, q, _PIPE, goal, 0.0, _DT))
        q = integrate(robot, q, out.ydot, _DT)
    return mission, ControlState(robot, q, _PIPE, goal, 0.0, _DT)


def measure(n: int = 3000) -> dict[str, float]:
    """Ticks per second and median µs of a full control tick, and of the solver alone."""
    robot = UVMSModel()
    mission, s = _typical(robot)
    q, obj, goal = s.q, s.T_world_obj, s.T_world_grasp_goal

    def tick() -> None:
        mission.step(ControlState(robot, q, obj, goal, 0.0, _DT))

    levels, _ = mission.levels(ControlState(robot, q, obj, goal, 0.0, _DT))
    for _ in range(200):  # warm-up
        tick()
    ticks = time_calls(lambda i: tick(), n)
    solves = time_calls(lambda i: mission.solver.solve(levels), n)
    tick_rate, tick_us = ticks.calls_per_s, 1e6 * ticks.median_s
    solve_rate, solve_us = solves.calls_per_s, 1e6 * solves.median_s
    rows = [len(lv.activation) for lv in levels]
    active = [int(np.count_nonzero(lv.activation)) for lv in levels]
    return {"tick_per_s": tick_rate, "tick_us": tick_us, "solve_per_s": solve_rate, "solve_us": solve_us, "rows": rows, "active": active}


def tpc_solve_section(n: int = 3000) -> str:
    """Markdown: TPC solves per second on one core for the grasp mission's stack, median µs per solve."""
    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    machine = f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, OMP_NUM_THREADS={threads}"
    m = measure(n)
    verdict = "meets" if m["tick_per_s"] >= TARGET_SOLVES_PER_S else "misses"
    log.info("TPC: %.0f ticks/s, %.0f µs median per tick", m["tick_per_s"], m["tick_us"])
    return "\n".join(
        [
            "## Task-priority control (one core)",
            "",
            "Grasp mission, approach stack (5 levels: joint limits + camera centering; manipulability + camera",
            "distance + camera height; horizontal attitude; end-effector approach; vehicle motion minimality),",
            f"3 s into a kinematic approach of a pipe; rows per level {m['rows']}, active rows {m['active']}.",
            "",
            "| measured | solves/s | median µs |",
            "| --- | ---: | ---: |",
            f"| full tick (kinematics, objectives, TPC, limits) | {m['tick_per_s']:.0f} | {m['tick_us']:.0f} |",
            f"| TPC solver alone | {m['solve_per_s']:.0f} | {m['solve_us']:.0f} |",
            "",
            f"Target ≥ {TARGET_SOLVES_PER_S:.0f} solves/s for the full tick: {verdict} it ({n} ticks; {machine}).",
            "",
        ]
    )


def tpc_section(n: int = 3000) -> str:
    """The section as the page prints it: `tpc_solve_section`, then the command, the date and the machine."""
    return f"{tpc_solve_section(n).rstrip()}\n\n{command('`maris bench --only tpc`')}; {machine_description()}."
