"""The report of ``apprentice demo``: figures (PNG), an animation (GIF) and ``report.md``."""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

import dmpplus
from apprentice.fileio import save_figure, write_text_atomic
from apprentice.robot.evaluation import InsertionComparison, insertion_vs_batch
from apprentice.robot.execution import TRACKING_TOLERANCE_MM, ExecutionResult
from apprentice.robot.figurines import FIGURINES, figurine
from apprentice.robot.glue import deposit
from apprentice.robot.render import Backend, SceneRenderer
from apprentice.robot.task_model import TaskModel, default_times, tool_path

if TYPE_CHECKING:
    from apprentice.app.demo import DemoRun

__all__ = ["write_report"]

logger = logging.getLogger(__name__)

_SEGMENT_COLOURS = {"body_right": "tab:blue", "head": "tab:red", "body_left": "tab:green"}
_NAMES = {"figurine_one": "bear", "figurine_two": "rabbit"}


def _save(fig, path: Path) -> str:
    return save_figure(fig, path, dpi=110, bbox_inches="tight").name


def plot_figurines(out: Path) -> str:
    """Both outlines, their segments coloured, with lengths."""
    fig = Figure(figsize=(9, 5.5))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, name in zip(axes, FIGURINES, strict=True):
        shape = figurine(name)
        for seg in shape.segments:
            xy = shape.points[seg.start : seg.stop + 1]
            ax.plot(
                *xy.T,
                color=_SEGMENT_COLOURS[seg.name],
                lw=2,
                label=f"{seg.name}: {seg.length:.0f} mm",
            )
        ax.plot(*shape.points[0], "ko")
        ax.annotate("start/end", shape.points[0], textcoords="offset points", xytext=(6, -12))
        ax.set_title(f"{name} ({_NAMES[name]}): {shape.length:.0f} mm")
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.grid(alpha=0.3)
        ax.legend(loc="center", fontsize=8)
    axes[0].set_ylabel("y (mm, workpiece frame)")
    fig.suptitle("The two figurines: same body, the rabbit's head takes twice as long to trace")
    return _save(fig, out / "figurines.png")


def plot_paths(
    out: Path,
    filename: str,
    title: str,
    demos: list,
    model: TaskModel,
    execution: ExecutionResult,
) -> str:
    """Demonstration(s), the learned rollout and the executed tip path, in the plane and in time.

    ``demos`` holds ``(demonstration, line style, start time on the learned trajectory or None
    to leave it out of the time plot)``.
    """
    fig = Figure(figsize=(12, 5.5))
    ax, ax_t = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1, 1.4]})
    learned = tool_path(model)
    for demo, style, t_offset in demos:
        ax.plot(*demo.position[:, :2].T, style, lw=1, label=f"demonstration: {demo.label}")
        if t_offset is not None:
            ax_t.plot(
                demo.t - demo.t[0] + t_offset,
                demo.position[:, 0],
                style,
                lw=1,
                label=f"demonstration x ({demo.label})",
            )
    ax.plot(*learned[:, :2].T, "-", color="tab:orange", lw=1.5, label="learned (DMP+ rollout)")
    ax.plot(
        *execution.executed[:, :2].T, "--", color="tab:green", lw=1.2, label="executed (measured)"
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    t_learned = default_times(model)
    ax_t.plot(t_learned, learned[:, 0], color="tab:orange", lw=1.5, label="learned x")
    t_exec = execution.t / execution.tau
    ax_t.plot(
        t_exec,
        execution.executed[:, 0],
        "--",
        color="tab:green",
        lw=1.2,
        label=f"executed x (time / tau, tau = {execution.tau:.2f})",
    )
    ax_t.set_xlabel("time on the learned trajectory (s)")
    ax_t.set_ylabel("x (mm)")
    ax_t.grid(alpha=0.3)
    ax_err = ax_t.twinx()
    ax_err.plot(
        t_exec,
        execution.tracking_error_mm,
        color="tab:purple",
        lw=0.8,
        label="|executed - planned| (mm)",
    )
    ax_err.axhline(TRACKING_TOLERANCE_MM, color="tab:purple", ls=":", lw=0.8)
    ax_err.set_ylabel("tracking error (mm)", color="tab:purple")
    ax_err.set_ylim(0, 2 * TRACKING_TOLERANCE_MM)
    lines = ax_t.get_legend_handles_labels()
    lines2 = ax_err.get_legend_handles_labels()
    ax_t.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="upper right")
    fig.suptitle(title)
    return _save(fig, out / filename)


def plot_insertion(out: Path, c: InsertionComparison) -> str:
    """Insertion against batch learning, the paper's Fig. 6 on the robot."""
    fig = Figure(figsize=(15, 5))
    axes = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1, 1.5, 1]})
    ref = c.reference
    ins, bat = c.inserted.rollout(), c.batch.rollout()
    ax = axes[0]
    ax.plot(*ref.position[:, :2].T, color="0.6", lw=3, label="combined demonstration")
    ax.plot(
        *ins[:, :2].T, color="tab:red", lw=1.2, label=f"insertion, MSE {c.mse_inserted:.4f} mm²"
    )
    ax.plot(
        *bat[:, :2].T, "--", color="tab:blue", lw=1.2, label=f"batch, MSE {c.mse_batch:.4f} mm²"
    )
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("the rabbit: bear model + new head")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax = axes[1]
    n = min(len(ins), ref.n_samples)
    ax.plot(
        ref.t[:n],
        np.linalg.norm(ins[:n] - ref.position[:n], axis=1),
        color="tab:red",
        lw=0.8,
        label="insertion",
    )
    ax.plot(
        ref.t, np.linalg.norm(bat - ref.position, axis=1), color="tab:blue", lw=0.8, label="batch"
    )
    ax.axvspan(c.t_start, c.t_start + c.partial_duration, color="tab:red", alpha=0.08)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance to the combined demonstration (mm)")
    ax.set_title("reproduction error (shaded: the inserted head)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[2]
    T = c.inserted.duration_
    centres = (1 - c.inserted.centers_) * T
    relearned = np.zeros(len(centres), dtype=bool)
    relearned[np.asarray(c.inserted.relearned_kernels_, dtype=np.intp)] = True
    ax.eventplot([centres[~relearned]], lineoffsets=1, colors="0.5", linelengths=0.8)
    ax.eventplot([centres[relearned]], lineoffsets=2, colors="tab:red", linelengths=0.8)
    ax.eventplot(
        [(1 - c.batch.centers_) * c.batch.duration_],
        lineoffsets=3,
        colors="tab:blue",
        linelengths=0.8,
    )
    ax.set_yticks(
        [1, 2, 3],
        [
            f"kept ({(~relearned).sum()})",
            f"re-learned ({relearned.sum()})",
            f"batch ({c.batch.n_kernels_})",
        ],
    )
    ax.set_xlabel("kernel centre (s)")
    ax.set_title("kernels: insertion re-learns the head and its junctions")
    fig.suptitle("Insertion against batch learning (Fig. 6 of the paper, on the figurines)")
    return _save(fig, out / "insertion_vs_batch.png")


def _relearned(model) -> str:
    """``"103 (100 new, 3 old)"`` for an adapted model, ``"-"`` for a learned one."""
    relearned = len(getattr(model, "relearned_kernels_", []))
    if not relearned:
        return "-"
    new = len(getattr(model, "new_kernels_", []))
    return f"{relearned} ({new} new, {relearned - new} old at the junctions)"


def _table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _late_checks(demo: DemoRun) -> str:
    """What the watchdog's late liveness checks mean (the log's "ran ... late" lines)."""
    if not demo.late_checks:
        return "Its liveness check ran on time throughout."
    worse = demo.max_check_delay_s > demo.heartbeat_timeout_s
    return (
        f"Its liveness check (every state is checked as it arrives; the timer checks that "
        f"states still arrive) ran late {demo.late_checks} time(s), by up to "
        f"{demo.max_check_delay_s:.2f} s, while the event loop was busy: a stopped state stream "
        "would have been noticed that much later"
        + (", more than one heartbeat timeout late." if worse else ", within one timeout.")
    )


def write_report(
    demo: DemoRun, out: Path, backend: Backend = "auto", frames: int = 60, dialogue_s: float = 0.0
) -> Path:
    """Draw the figures and write ``out/report.md``; returns its path.

    Parameters
    ----------
    demo : DemoRun
        What :func:`apprentice.app.demo.run_dialogue` returned.
    out : Path
        The report directory.
    backend : {"auto", "mujoco", "matplotlib"}
        Renderer of the cell pictures.
    frames : int
        Frames of the animation.
    dialogue_s : float
        Wall time of the scripted session, s.
    """
    start = time.perf_counter()
    controller, source = demo.controller, demo.source
    executions = controller.executions
    bear_demo = next((d for d in source.recorded if d.label == "figurine_one"), None)
    head_demo = next((d for d in source.recorded if d.label == "figurine_two/head"), None)
    figures: dict[str, str] = {"figurines": plot_figurines(out)}
    comparison = None
    if bear_demo is not None and "figurine_one" in demo.models and executions:
        figures["bear"] = plot_paths(
            out,
            "paths_bear.png",
            "The bear: demonstration, learned path and execution",
            [(bear_demo, "k-", 0.0)],
            demo.models["figurine_one"],
            executions[0],
        )
    bear_model = demo.models.get("figurine_one")
    if (
        bear_demo is not None
        and head_demo is not None
        and isinstance(bear_model, dmpplus.DMPPlus)  # the comparison is of path models
        and "figurine_two" in demo.models
        and len(executions) > 1
    ):
        comparison = insertion_vs_batch(bear_model, bear_demo, head_demo, phi=controller.phi)
        figures["insertion"] = plot_insertion(out, comparison)
        figures["rabbit"] = plot_paths(
            out,
            "paths_rabbit.png",
            "The rabbit: bear's body + re-taught head, learned and executed",
            [(bear_demo, "-", None), (head_demo, "k-", comparison.t_start)],
            demo.models["figurine_two"],
            executions[1],
        )
    saved = _save_demonstrations(source.recorded, out / "demonstrations")
    render_start = time.perf_counter()
    shapes = ("figurine_one", "figurine_two")
    with SceneRenderer(backend=backend) as renderer:
        for k, execution in enumerate(executions[:2]):
            name, outline = _NAMES[shapes[k]], figurine(shapes[k]).points
            figures[f"glue_{name}"] = renderer.save(
                out / f"glue_{name}.png",
                execution.joints[-1],
                glue=execution.glue,
                camera="top",
                show_robot=False,
                outline=outline,
            ).name
            if k == len(executions) - 1:
                mid = len(execution.joints) // 2
                so_far = deposit(
                    execution.executed[: mid + 1],
                    execution.valve_open[: mid + 1],
                    execution.glue.glue_type,
                    execution.glue.spacing_mm,
                )
                figures["cell"] = renderer.save(
                    out / "cell.png", execution.joints[mid], glue=so_far, outline=outline
                ).name
        backend_used = renderer.backend
    if executions and len(executions[-1].joints):
        with SceneRenderer(width=320, height=240, backend=backend) as renderer:
            figures["animation"] = renderer.animate(
                executions[-1],
                out / "execution.gif",
                max_frames=frames,
                outline=figurine(shapes[min(len(executions), 2) - 1]).points,
            ).name
    render_s = time.perf_counter() - render_start
    text = _markdown(
        demo,
        figures,
        comparison,
        saved,
        backend_used if executions else "none",
        dialogue_s,
        time.perf_counter() - start,
        render_s,
    )
    path = out / "report.md"
    write_text_atomic(path, text)
    logger.info("wrote %s", path)
    return path


def _save_demonstrations(demos: list, directory: Path) -> dict[str, list[str]]:
    """Each recording as CSV, ROS 2 bag and ROS 1 bag; label -> paths relative to the report."""
    directory.mkdir(parents=True, exist_ok=True)
    saved = {}
    for demo in demos:
        stem = demo.label.replace("/", "__")
        files = [
            demo.save_csv(directory / f"{stem}.csv"),
            demo.save_rosbag(directory / f"{stem}_ros2"),
            demo.save_rosbag(directory / f"{stem}.bag"),
        ]
        saved[demo.label] = [f"{directory.name}/{f.name}" for f in files]
    return saved


def _markdown(demo, figures, comparison, saved, backend, dialogue_s, report_s, render_s) -> str:
    controller = demo.controller
    ex = controller.executions
    parts = ["# The gluing demonstration", ""]
    parts += [
        "A scripted operator talks (in text) to the real dialogue system: rule-based NLU, the "
        "finite-state dialogue manager, the knowledge base (RDF store, SHACL validation, "
        "SPARQL recommendations) and the skill server, which drives the LAP controller of the "
        "simulated KUKA LBR iiwa 14 (MuJoCo, 2 ms physics, 50 Hz control). Demonstrations are "
        "taught kinaesthetically: a virtual operator guides the compliant arm; the recording is "
        "the robot's own measured joints at 50 Hz and their forward kinematics. The robot "
        "publishes its state on the bus every cycle, where the system's watchdog checks it.",
        "",
        f"Watchdog alarms during the run: {', '.join(demo.alarms) if demo.alarms else 'none'} "
        f"(heartbeat timeout {demo.heartbeat_timeout_s} s). {_late_checks(demo)}",
        "",
        "## The figurines",
        "",
        f"![figurines]({figures['figurines']})",
        "",
    ]
    one, two = figurine("figurine_one"), figurine("figurine_two")
    parts += [
        _table(
            ["figurine", "outline (mm)", "head (mm)", "body (mm)"],
            [
                [
                    f"{f.name} ({_NAMES[f.name]})",
                    f"{f.length:.1f}",
                    f"{f.segment('head').length:.1f}",
                    f"{f.segment('body_right').length + f.segment('body_left').length:.1f}",
                ]
                for f in (one, two)
            ],
        ),
        "",
        f"Head ratio rabbit/bear: {two.segment('head').length / one.segment('head').length:.3f}.",
        "",
        "## Transcript",
        "",
    ]
    for who, text in demo.transcript:
        parts.append(f"- *{text}*" if who == "note" else f"- **{who}**: {text}")
    parts += ["", "## Demonstrations, learned paths and executions", ""]
    rows = []
    for d in demo.source.recorded:
        rows.append(
            [
                d.label,
                d.n_samples,
                f"{d.sample_rate:.1f}",
                f"{d.duration:.2f}",
                f"{d.path_length:.1f}",
                ", ".join(f"`{f}`" for f in saved.get(d.label, [])),
            ]
        )
    parts += [
        _table(
            [
                "demonstration",
                "samples",
                "rate (Hz)",
                "duration (s)",
                "path (mm)",
                "files (CSV, ROS 2 bag, ROS 1 bag)",
            ],
            rows,
        ),
        "",
    ]
    rows = []
    for name, model in demo.models.items():
        rows.append(
            [
                f"{name} ({_NAMES[name]})",
                model.n_kernels_,
                f"{model.duration_:.2f}",
                _relearned(model),
            ]
        )
    parts += [_table(["learned task", "kernels", "duration (s)", "re-learned kernels"], rows), ""]
    for key in ("bear", "rabbit"):
        if key in figures:
            parts += [f"![{key}]({figures[key]})", ""]
    rows = []
    for name, e in zip(("bear", "rabbit"), ex, strict=False):
        s = e.summary()
        rows.append(
            [
                name,
                f"{e.speed_mm_s:g}",
                f"{s['tau']:.3f}",
                f"{s['duration_s']:.2f}",
                f"{s['max_error_mm']:.3f}",
                f"{s['rms_error_mm']:.3f}",
                e.glue.glue_type,
                f"{e.glue.length_mm:.0f}",
                f"{s['glue_ml']:.2f}",
                f"{s['realtime_factor']:.1f}x",
                "yes" if e.completed else f"no ({s['fault']})",
            ]
        )
    parts += [
        _table(
            [
                "execution",
                "speed (mm/s)",
                "tau",
                "robot time (s)",
                "max error (mm)",
                "RMS error (mm)",
                "glue",
                "bead (mm)",
                "glue (ml)",
                "real-time factor",
                "completed",
            ],
            rows,
        ),
        "",
        f"Tracking tolerance (executed against planned tip position, every cycle): "
        f"{TRACKING_TOLERANCE_MM} mm.",
        "",
    ]
    if comparison is not None:
        s = comparison.summary()
        parts += [
            "## Insertion against batch learning",
            "",
            f"The reference is the combined demonstration: the bear's recording with its head "
            f"({comparison.t_start:.2f} s to {comparison.t_end:.2f} s) replaced by the rabbit's "
            f"head recording. Insertion edits the bear's model; batch learning fits the reference "
            f"from scratch with the same threshold phi = {controller.phi} mm².",
            "",
            _table(
                ["method", "MSE (mm²)", "kernels", "re-learned", "time (ms)"],
                [
                    [
                        "insertion",
                        f"{s['mse_inserted_mm2']:.4f}",
                        s["kernels_inserted"],
                        s["relearned_kernels"],
                        f"{s['seconds_inserted'] * 1e3:.0f}",
                    ],
                    [
                        "batch",
                        f"{s['mse_batch_mm2']:.4f}",
                        s["kernels_batch"],
                        s["kernels_batch"],
                        f"{s['seconds_batch'] * 1e3:.0f}",
                    ],
                ],
            ),
            "",
            f"![insertion vs batch]({figures['insertion']})",
            "",
        ]
    parts += ["## Glue on the workpieces", ""]
    for key in ("glue_bear", "glue_rabbit", "cell", "animation"):
        if key in figures:
            parts += [f"![{key}]({figures[key]})", ""]
    parts += [f"Pictures rendered with: {backend}.", "", "## Timing", ""]
    rows = [[f"`{line}`", f"{seconds:.2f}"] for line, seconds in demo.timings]
    parts += [
        _table(["operator line", "wall time of the reply (s)"], rows),
        "",
        f"Scripted session: {dialogue_s:.1f} s; figures and report: {report_s:.1f} s "
        f"(of which rendering {render_s:.1f} s).",
        "",
        "Learned tasks in the knowledge base:",
        "",
        *[f"- `{line}`" for line in demo.learned_tasks],
        "",
    ]
    return "\n".join(parts)
