# plot.py - a picture of a run: tool path over the workpiece, force and velocity per direction
"""Draw a run as a PNG (matplotlib with the Agg backend, imported only when a plot is asked for).

Left: the tool path over the workpiece (its polylines from the world description, so the picture
needs no backend), coloured by move, with the tool's outline at the start and the end and a dot
where each move ended. Right, against time: the measured force of each force direction beside its
setpoint, the commanded and measured velocity of each translation, and the task frame's angle
and the tracking estimate. Move boundaries are drawn as thin vertical lines labelled with the
`until` line that fired.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

__all__ = ["plot_run", "plot"]

_MOVE_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
                 "#17becf")


def _world(plan, backend=None, base_dir: Optional[str] = None):
    """The world description for the picture: backend geometry if offered, else the plan's world."""
    if backend is not None and hasattr(backend, "geometry"):
        try:
            return backend.geometry()
        except Exception:
            pass
    if backend is not None and getattr(backend, "world", None) is not None:
        return backend.world
    if plan is None:
        return None
    try:
        from ..backends.worlds import build_world
        return build_world(plan.world, base_dir)
    except Exception:
        return None  # a world we cannot draw: the path alone still tells the story


def plot_run(result, path: str, plan=None, *, backend=None, base_dir: Optional[str] = None,
             title: Optional[str] = None) -> str:
    """Write a PNG of ``result`` (a RunResult) to ``path``; returns the path."""
    if getattr(result.trace, "spatial", False):  # six directions: plot3d.py draws those
        from .plot3d import plot_spatial_run
        return plot_spatial_run(result, path, plan, backend=backend, title=title)
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.gridspec import GridSpec

    tr = result.trace
    if base_dir is None and plan is not None and getattr(plan, "source", None):
        import os
        base_dir = os.path.dirname(os.path.abspath(plan.source))
    world = _world(plan, backend, base_dir)
    fig = plt.figure(figsize=(15, 8.5), dpi=110)
    grid = GridSpec(3, 2, figure=fig, width_ratios=(1.05, 1.0), hspace=0.32, wspace=0.16,
                    left=0.05, right=0.95, top=0.9, bottom=0.07)
    ax_path = fig.add_subplot(grid[:, 0])
    ax_f = fig.add_subplot(grid[0, 1])
    ax_v = fig.add_subplot(grid[1, 1], sharex=ax_f)
    ax_a = fig.add_subplot(grid[2, 1], sharex=ax_f)
    heading = title or (f"{getattr(plan, 'source', 'run')}  —  {result.outcome}: {result.message}")
    fig.suptitle(heading, fontsize=13, fontweight="bold",
                 color={"done": "#1a7f37", "fail": "#b35900", "stopped": "#c00000"}.get(result.outcome, "black"))
    if len(tr) == 0:
        ax_path.text(0.5, 0.5, "no ticks ran", ha="center", va="center", transform=ax_path.transAxes)
        fig.savefig(path)
        plt.close(fig)
        return path
    t = tr["t"]
    move = tr["move"].astype(int)
    _draw_path(ax_path, tr, move, world, result, plan)
    _draw_forces(ax_f, tr, t, move, plan)
    _draw_velocities(ax_v, tr, t)
    _draw_angles(ax_a, tr, t)
    for ax in (ax_f, ax_v, ax_a):
        _move_marks(ax, result, t, label=ax is ax_f)
        ax.grid(True, alpha=0.3)
        ax.margins(x=0.01)
    ax_a.set_xlabel("time (s)")
    fig.savefig(path)
    plt.close(fig)
    return path


plot = plot_run


def _draw_path(ax, tr, move, world, result, plan) -> None:
    x, y = tr["x"], tr["y"]
    if world is not None:
        chains = world.outline() if hasattr(world, "outline") else list(world)
        for chain in chains:
            pts = np.asarray(chain, dtype=float)
            if len(pts) < 2:
                continue
            closed = np.allclose(pts[0], pts[-1])
            if closed:
                ax.fill(pts[:, 0], pts[:, 1], color="#d9d9d9", zorder=0)
            ax.plot(pts[:, 0], pts[:, 1], color="#606060", lw=1.2, zorder=1)
    for k in np.unique(move):
        sel = move == k
        colour = _MOVE_COLOURS[k % len(_MOVE_COLOURS)]
        label = f"move {k + 1}"
        if k < len(result.moves):
            m = result.moves[k]
            label = f"move {k + 1} (line {m.line}): {m.outcome}"
        ax.plot(x[sel], y[sel], color=colour, lw=2.0, label=label, zorder=3)
        ax.plot(x[sel][-1], y[sel][-1], "o", color=colour, ms=6, zorder=4,
                markeredgecolor="white")
    tool = getattr(world, "tool", None) if world is not None else None
    if tool is not None and hasattr(tool, "outline"):
        from ..backends.base import Pose
        for i, style in ((0, dict(color="#404040", ls="--", lw=1.0)),
                         (len(tr) - 1, dict(color="black", lw=1.4))):
            outline = np.asarray(tool.outline(Pose(x[i], y[i], tr["az"][i])))
            ax.plot(outline[:, 0], outline[:, 1], zorder=5, **style)
    # the task frame's x axis along the path, so a tracked frame shows how it turned
    n = len(tr)
    if n > 2:
        span = max(np.ptp(x), np.ptp(y), 1.0)
        every = max(1, n // 14)
        idx = np.arange(0, n, every)
        ax.quiver(tr["tf_x"][idx], tr["tf_y"][idx], np.cos(tr["tf_az"][idx]), np.sin(tr["tf_az"][idx]),
                  angles="xy", scale_units="xy", scale=1.0 / (0.06 * span), width=0.003,
                  color="#555555", alpha=0.7, zorder=6)
    ax.plot(x[0], y[0], marker="s", color="black", ms=6, zorder=6)
    ax.annotate("start", (x[0], y[0]), textcoords="offset points", xytext=(6, -12), fontsize=9)
    _frame_the_path(ax, x, y, world)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("tool path over the workpiece (arrows: task-frame x axis)", fontsize=10)
    ax.legend(loc="best", fontsize=8, framealpha=0.85)
    ax.grid(True, alpha=0.25)


def _frame_the_path(ax, x, y, world) -> None:
    """Limits around the tool path with a margin (the workpiece may be much larger)."""
    span = 1.3 * max(np.ptp(x), np.ptp(y), 20.0)  # a square window: a straight path stays readable
    cx, cy = 0.5 * (np.min(x) + np.max(x)), 0.5 * (np.min(y) + np.max(y))
    ax.set_xlim(cx - 0.5 * span, cx + 0.5 * span)
    ax.set_ylim(cy - 0.5 * span, cy + 0.5 * span)


def _direction_modes(plan):
    modes = {"x": set(), "y": set(), "az": set()}
    if plan is None:
        return modes
    for m in plan.sequence:
        for d, p in m.directions.items():
            if d in modes:
                modes[d].add(p.mode)
    return modes


def _draw_forces(ax, tr, t, move, plan) -> None:
    modes = _direction_modes(plan)
    colours = {"x": "#1f77b4", "y": "#d62728"}
    for d, col in (("x", "fx"), ("y", "fy")):
        shown = plan is None or "force" in modes[d] or np.ptp(tr[col]) > 0.05
        if not shown:
            continue
        ax.plot(t, tr[col], color=colours[d], lw=1.3, label=f"{d} force (measured)")
        sp = tr[f"sp_{d}"]
        if plan is not None:
            force_rows = _rows_in_mode(plan, move, d, "force")
            sp = np.where(force_rows, sp, np.nan)
        if np.any(np.isfinite(sp)):
            ax.plot(t, sp, color=colours[d], lw=1.0, ls="--", label=f"{d} force setpoint")
    ax.set_ylabel("force (N)")
    mz = tr["mz"]
    handles, labels = ax.get_legend_handles_labels()
    if np.ptp(mz) > 0.5:
        twin = ax.twinx()
        line, = twin.plot(t, mz, color="#7f7f7f", lw=0.9, alpha=0.8)
        twin.set_ylabel("az torque (N·mm)", color="#7f7f7f")
        twin.tick_params(axis="y", colors="#7f7f7f")
        handles, labels = handles + [line], labels + ["az torque (right axis)"]
    ax.set_title("measured wrench in the task frame", fontsize=10)
    ax.legend(handles, labels, loc="best", fontsize=8, ncol=2, framealpha=0.85)


def _rows_in_mode(plan, move, d, mode) -> np.ndarray:
    flags = np.array([m.directions[d].mode == mode if d in m.directions else False
                      for m in plan.sequence] + [False])
    return flags[np.clip(move, 0, len(flags) - 1)]


def _draw_velocities(ax, tr, t) -> None:
    for d, cmd, meas, colour in (("x", "vx", "mvx", "#1f77b4"), ("y", "vy", "mvy", "#d62728")):
        if np.ptp(tr[cmd]) < 1e-9 and np.ptp(tr[meas]) < 1e-3 and abs(tr[cmd][0]) < 1e-9:
            continue
        ax.plot(t, tr[meas], color=colour, lw=1.3, label=f"{d} velocity (measured)")
        ax.plot(t, tr[cmd], color=colour, lw=0.9, ls=":", label=f"{d} velocity (commanded)")
    # the PI's one-tick kick on a force step can dwarf the rest: clip the view to the bulk
    data = np.concatenate([tr["mvx"], tr["mvy"]])
    if data.size:
        lo, hi = np.percentile(data, [0.5, 99.5])
        pad = 0.15 * max(hi - lo, 1.0)
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_ylabel("velocity (mm/s)")
    ax.set_title("tool velocity in the task frame (commanded dotted)", fontsize=10)
    if ax.lines:
        ax.legend(loc="best", fontsize=8, ncol=2, framealpha=0.85)


def _draw_angles(ax, tr, t) -> None:
    deg = 180.0 / math.pi
    ax.plot(t, tr["tf_az"] * deg, color="#2ca02c", lw=1.4, label="task frame az")
    ax.plot(t, tr["az"] * deg, color="#9467bd", lw=1.0, ls="--", label="tool az")
    ax.set_ylabel("angle (deg)")
    both = np.concatenate([tr["tf_az"], tr["az"]]) * deg
    if np.ptp(both) < 2.0:  # a frame that does not turn: show it flat, not its rounding noise
        mid = 0.5 * (np.min(both) + np.max(both))
        ax.set_ylim(mid - 2.0, mid + 2.0)
    theta = tr["theta"]
    if np.any(np.abs(theta) > 0):
        twin = ax.twinx()
        twin.plot(t, theta * deg, color="#ff7f0e", lw=0.9, alpha=0.9, label="tracking estimate θ")
        twin.set_ylabel("θ (deg)", color="#ff7f0e")
        twin.tick_params(axis="y", colors="#ff7f0e")
        twin.legend(loc="lower right", fontsize=8, framealpha=0.85)
    ax.set_title("orientation", fontsize=10)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.85)


def _move_marks(ax, result, t, label: bool) -> None:
    for k, m in enumerate(result.moves):
        if k + 1 < len(result.moves) or m.outcome == "stopped":
            ax.axvline(m.t_end, color="black" if m.outcome != "stopped" else "#c00000",
                       lw=0.7, ls="-", alpha=0.5)
        if label:
            text = f"{m.fired_line}: {m.fired_text}" if m.fired_line else m.outcome
            ax.annotate(text, (m.t_end, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(-3, -4), textcoords="offset points", ha="right", va="top",
                        fontsize=7.5, rotation=90, color="#333333")
