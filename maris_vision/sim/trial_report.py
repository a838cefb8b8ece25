"""`maris grasp`'s report.md: the summary, one row per trial, and plots of what happened.

Plots: trajectories of the vehicle and the grasp frame (top view and height over time), task
activations over time (the first trial, and the first failure if any), and the filtered object
estimate's error over time for every trial.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from maris_vision.sim.grasp_trial import CONFIDENT, IN_HAND_TOLERANCE


def write_report(out: Path, summary: dict, results: list[dict]) -> Path:
    """Write report.md and its PNGs into `out`."""
    plots = [_trajectories(out, results), _pose_errors(out, results)]
    shown = [results[0]] + [r for r in results if not r["record"]["success"]][:1]
    plots += [_activations(out, r) for r in shown]
    t = summary["time_to_grasp_s"]
    lines = [
        "# Grasp trials",
        "",
        f"{summary['trials']} trials, seed {summary['seed']}, water {summary['water']}, poses from `{summary['pose_source']}`.",
        "",
        "| figure | value |",
        "| --- | ---: |",
        f"| success rate | {100 * summary['success_rate']:.1f} % |",
        f"| time to grasp, mean / p90 | {_s(t['mean'])} / {_s(t['p90'])} |",
        f"| joint-limit violations | {summary['joint_limit_violations']} |",
        f"| seabed collisions (hull, arm links) | {summary['seabed_collisions']} |",
        f"| largest roll/pitch during the approach | {summary['max_roll_pitch_approach_deg']:.1f} deg |",
        f"| lift and hold: poses with confidence >= {CONFIDENT} beyond {1e3 * IN_HAND_TOLERANCE[0]:.0f} mm / {IN_HAND_TOLERANCE[1]:.0f} deg "
        f"of the truth | {summary['in_hand_confident_wrong']} of {summary['in_hand_frames']} frames |",
        "",
        "| trial | object | water | lighting | current max | outcome | time to grasp | attempts | vision accepted / frames | reason |",
        "| ---: | --- | --- | --- | ---: | --- | ---: | ---: | ---: | --- |",
    ]
    for result in results:
        r, s = result["record"], result["record"]["spec"]
        lines.append(f"| {s['index']} | {s['object_name']} | {s['water']} | {s['lighting']} | {s['current_max_m_s']:.2f} m/s | "
                     f"{'success' if r['success'] else 'failure'} | {_s(r['time_to_grasp_s'])} | {r['grasp_attempts']} | "
                     f"{r['vision_accepted']} / {r['vision_frames']} | {r['reason']} |")  # fmt: skip
    lines += ["", *[f"![{p.stem}]({p.name})" for p in plots], ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path


def _s(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} s"


def _trajectories(out: Path, results: list[dict]) -> Path:
    fig, (top, height) = plt.subplots(1, 2, figsize=(12, 5))
    for result in results:
        series, index = result["series"], result["record"]["spec"]["index"]
        vehicle, ee, obj = (np.array(series[k]) for k in ("vehicle_xyz", "ee_xyz", "object_xyz"))
        if len(vehicle) == 0:
            continue
        line = top.plot(vehicle[:, 0], vehicle[:, 1], lw=1, label=f"trial {index} vehicle")[0]
        top.plot(ee[:, 0], ee[:, 1], lw=1, ls="--", color=line.get_color())
        top.plot(obj[0, 0], obj[0, 1], "o", color=line.get_color())
        height.plot(series["t"], ee[:, 2], lw=1, color=line.get_color())
        height.plot(series["t"], obj[:, 2], lw=1, ls=":", color=line.get_color())
    top.set(xlabel="x (m)", ylabel="y (m)", title="top view: vehicle (solid), grasp frame (dashed), object (dot)", aspect="equal")
    height.set(xlabel="time (s)", ylabel="z (m)", title="grasp frame (solid) and object (dotted) height")
    return _save(fig, out / "trajectories.png")


def _pose_errors(out: Path, results: list[dict]) -> Path:
    fig, ax = plt.subplots(figsize=(10, 4))
    for result in results:
        series = result["series"]
        errors = [np.nan if e is None else e for e in series["pose_error_mm"]]
        ax.plot(series["t"], errors, lw=1, label=f"trial {result['record']['spec']['index']}")
    ax.set(xlabel="time (s)", ylabel="error (mm)", title="filtered object estimate vs truth", yscale="log")
    return _save(fig, out / "pose_error.png")


def _activations(out: Path, result: dict) -> Path:
    series, index = result["series"], result["record"]["spec"]["index"]
    names = sorted({k for a in series["activations"] for k in a})
    fig, (ax, actions) = plt.subplots(2, 1, figsize=(10, 6), sharex=True, gridspec_kw={"height_ratios": [4, 1]})
    for name in names:
        ax.plot(series["t"], [a.get(name, 0.0) for a in series["activations"]], lw=1, label=name)
    ax.set(ylabel="activation", title=f"trial {index}: task activations", ylim=(-0.05, 1.05))
    ax.legend(fontsize=7, ncol=3, loc="upper right")
    labels = sorted(set(series["action"]))
    actions.plot(series["t"], [labels.index(a) for a in series["action"]], drawstyle="steps-post")
    actions.set(yticks=range(len(labels)), yticklabels=labels, xlabel="time (s)")
    return _save(fig, out / f"activations_trial_{index:03d}.png")


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
