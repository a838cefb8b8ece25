"""`make bench` section for the task-priority controller: TPC solves per second on one core.

Measured on the grasp mission's full approach stack (five levels, every objective evaluated) at a
typical configuration: 3 s into an approach of a pipe on the floor, when several inequality
objectives are in their transition zones. One "solve" is a whole control tick as the simulation
runs it: the configuration's update (forward kinematics and Jacobians), every objective, the
unified algorithm and the velocity limits. The solver alone is timed too, and the project's
reference workload before and after, so that figures from different machines (or from one machine
at different loads) can be compared.
"""

from __future__ import annotations

import logging
import os
import platform

import numpy as np

from maris_vision.bench.report import command, machine_description
from maris_vision.bench.timing import one_thread, reference_workload_ms, time_calls
from maris_vision.control.configuration import Configuration
from maris_vision.control.mission import Mission, grasp_mission
from maris_vision.control.state import ControlState
from maris_vision.control.system import integrate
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
    mission, configuration = grasp_mission(robot), Configuration(robot)
    for _ in range(int(3.0 / _DT)):
        configuration.update(q)
        out = mission.step(ControlState(configuration, _PIPE, goal, 0.0, _DT))
        q = integrate(robot, q, out.ydot, _DT)
    configuration.update(q)
    return mission, ControlState(configuration, _PIPE, goal, 0.0, _DT)


def measure(n: int = 3000) -> dict[str, float]:
    """Ticks per second and median µs of a full control tick, and of the solver alone."""
    robot = UVMSModel()
    mission, s = _typical(robot)
    configuration, q, obj, goal = s.configuration, s.configuration.q, s.T_world_obj, s.T_world_grasp_goal

    def tick() -> None:
        configuration.update(q)
        mission.step(ControlState(configuration, obj, goal, 0.0, _DT))

    levels, _ = mission.levels(mission.aimed(s))  # as the tick solves them: the approach aims above the goal
    for _ in range(200):  # warm-up
        tick()
    ticks = time_calls(lambda i: tick(), n)
    solves = time_calls(lambda i: mission.solver.solve(levels), n)
    tick_rate, tick_us = ticks.calls_per_s, 1e6 * ticks.median_s
    solve_rate, solve_us = solves.calls_per_s, 1e6 * solves.median_s
    rows = [len(lv.activation) for lv in levels]
    active = [int(np.count_nonzero(lv.activation)) for lv in levels]
    return {"tick_per_s": tick_rate, "tick_us": tick_us, "solve_per_s": solve_rate, "solve_us": solve_us, "rows": rows, "active": active}


def _reference_one_thread_ms() -> float:
    """`reference_workload_ms` with torch and OpenCV limited to one thread, as the tracker's speed section runs it."""
    with one_thread():
        return reference_workload_ms()


def tpc_solve_section(n: int = 3000) -> str:
    """Markdown: TPC solves per second on one core for the grasp mission's stack, median µs per solve, beside the reference workload."""
    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    machine = f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, OMP_NUM_THREADS={threads}"
    reference_before = _reference_one_thread_ms()
    m = measure(n)
    reference_after = _reference_one_thread_ms()
    verdict = "meets" if m["tick_per_s"] >= TARGET_SOLVES_PER_S else "misses"
    # Median against median: how many full ticks run in the time of one reference workload (higher is faster code).
    ticks_per_reference = 1e3 * 0.5 * (reference_before + reference_after) / m["tick_us"]
    log.info("TPC: %.0f ticks/s, %.0f µs median per tick, %.1f ticks per reference workload", m["tick_per_s"], m["tick_us"], ticks_per_reference)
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
            "This machine's speed at the time: the reference workload (`reference_workload_ms`, a fixed one-thread OpenCV",
            f"blur, numpy exp/log and torch convolution) took {reference_before:.2f} ms before and {reference_after:.2f} ms after the timing;",
            f"full ticks per reference workload (its median time over the tick's): **{ticks_per_reference:.1f}**. Solves/s count",
            "every tick's wall time, other processes' included; the medians are less sensitive to them.",
            "",
            f"Target ≥ {TARGET_SOLVES_PER_S:.0f} solves/s for the full tick: {verdict} it ({n} ticks; {machine}).",
            "",
        ]
    )


def tpc_section(n: int = 3000) -> str:
    """The section as the page prints it: `tpc_solve_section`, then the command, the date and the machine."""
    return f"{tpc_solve_section(n).rstrip()}\n\n{command('`maris bench --only tpc`')}; {machine_description()}."
