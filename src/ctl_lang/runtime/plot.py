# plot.py - a picture of a run: tool path over the workpiece, force, force error, velocity, angle
"""Draw a planar run as a PNG (matplotlib with the Agg backend, imported only when a plot is
asked for).

Left: the tool path over the workpiece (its polylines from the world description, so the picture
needs no backend), coloured by move, with the tool's outline at the start and the end and a dot
where each move ended. Right, four rows: the measured force of each force direction beside its
setpoint; the force error (setpoint − measured) with what the compiler predicted for it; the
commanded and measured velocities; the task frame's and the tool's angle with the tracking
estimate.

How the right side is laid out, and why:

- **One column per move**, each as wide as its share of the run but never narrower than a
  seventh of it, so a 0.6 s approach before a 100 s contour move is read as easily as the
  contour (on one time axis it would be a few pixels). Each column is headed by its move's
  outcome and the `until` line that fired, in the move's colour: no label is drawn over a trace.
- A move that travels along the **contour** world's edge is drawn against the position along
  the edge (mm), with the straight, convex and concave pieces shaded, so the force error lines
  up with the piece that causes it; other moves are drawn against time.
- The **predicted force error** is the compiler's (the plan's predictions): on the contour's arcs
  a band from eq. (25) to the best model the plan carries (the lag-corrected or one-model
  value), +ΔF on convex and −ΔF on concave pieces; against a moving workpiece the steady error
  ``v0/K_vx``; with a position resolution the limit-cycle bound ``±k0·Δx/2``; otherwise zero.
- **No autoscaling of numerical noise**: each row spans at least a floor (0.5 N, 0.2 N of error,
  1 mm/s, 2°), so a frame that does not turn shows a flat line, not 1e-7° of "ringing".

More than :data:`MAX_COLUMNS` moves fall back to one time axis with thin lines at the move ends.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ["plot_run", "plot"]

_MOVE_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
                 "#17becf")
_PIECE_SHADES = {"convex": "#fde0c5", "concave": "#cfe3f5"}
MAX_COLUMNS = 6
MIN_SHARE = 1.0 / 7.0  # narrowest column, as a share of the right side
FLOORS = {"force": 0.5, "error": 0.2, "velocity": 1.0, "angle": 2.0,  # smallest span of a row
          "torque": 5.0}
PATH_MOVE = 50.0  # mm along the edge: a move that travels this far is drawn against position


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


@dataclass
class _Column:
    """One column of the right side: which rows of the trace, and against what."""

    rows: np.ndarray  # indices into the trace
    moves: list[int]  # move indices shown
    x: np.ndarray  # time (s) or position along the edge (mm)
    along_edge: bool
    title: str
    colour: str


def plot_run(result, path: str, plan=None, *, backend=None, base_dir: Optional[str] = None,
             title: Optional[str] = None) -> str:
    """Write a PNG of ``result`` (a RunResult) to ``path``; returns the path."""
    executed = getattr(result, "executed", None)
    if executed and plan is not None:  # control flow: the trace numbers the moves as they ran
        from dataclasses import replace
        plan = replace(plan, sequence=list(executed))
    if getattr(result.trace, "spatial", False):  # six directions: plot3d.py draws those
        from .plot3d import plot_spatial_run
        return plot_spatial_run(result, path, plan, backend=backend, title=title)
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.gridspec import GridSpec, GridSpecFromSubplotSpec

    tr = result.trace
    if base_dir is None and plan is not None and getattr(plan, "source", None):
        import os
        base_dir = os.path.dirname(os.path.abspath(plan.source))
    world = _world(plan, backend, base_dir)
    fig = plt.figure(figsize=(16, 9.5), dpi=100)
    outer = GridSpec(1, 2, figure=fig, width_ratios=(1.0, 1.5), wspace=0.12,
                     left=0.05, right=0.96, top=0.86, bottom=0.07)
    ax_path = fig.add_subplot(outer[0, 0])
    heading = title or (f"{getattr(plan, 'source', 'run')}  —  {result.outcome}: {result.message}")
    fig.suptitle(heading, fontsize=13, fontweight="bold",
                 color={"done": "#1a7f37", "fail": "#b35900", "stopped": "#c00000"}.get(result.outcome, "black"))
    if len(tr) == 0:
        ax_path.text(0.5, 0.5, "no ticks ran", ha="center", va="center", transform=ax_path.transAxes)
        fig.savefig(path)
        plt.close(fig)
        return path
    move = tr["move"].astype(int)
    _draw_path(ax_path, tr, move, world, result, plan)
    columns = _columns(result, tr, move, world)
    widths = _widths(columns)
    _wrap_titles(columns, widths)
    right = GridSpecFromSubplotSpec(4, len(columns), subplot_spec=outer[0, 1], width_ratios=widths,
                                    wspace=0.14, hspace=0.42)
    axes = [[None] * len(columns) for _ in range(4)]
    shared = (True, False, False, True)  # force and angle rows share one scale across the moves;
    # the error and velocity of an approach are far larger than a contour's, so those rows scale
    # per column (each still at least its floor)
    for c in range(len(columns)):
        for r in range(4):
            share_y = axes[r][0] if c and shared[r] else None
            share_x = axes[0][c] if r else None
            axes[r][c] = fig.add_subplot(right[r, c], sharey=share_y, sharex=share_x)
    widest = int(np.argmax(widths))
    rows_data = {"force": [], "error": [], "velocity": [], "angle": []}
    twins: list = []  # the tracking estimate's axes, one per column, given common limits below
    torque_twins: list = []  # the az torque's axes (right of the force row), likewise
    for c, col in enumerate(columns):
        ax_f, ax_e, ax_v, ax_a = (axes[r][c] for r in range(4))
        if col.along_edge:
            _shade_pieces(world, col, [ax_f, ax_e, ax_v, ax_a])
        rows_data["force"].append(_draw_forces(ax_f, tr, col, move, plan))
        _draw_torque(ax_f, tr, col, move, plan, torque_twins, last=c == len(columns) - 1)
        rows_data["error"].append(_draw_force_error(ax_e, tr, col, move, plan, world))
        rows_data["velocity"].append(_draw_velocities(ax_v, tr, col))
        rows_data["angle"].append(_draw_angles(ax_a, tr, col, twins, last=c == len(columns) - 1))
        ax_f.set_title(col.title, fontsize=8, color=col.colour, loc="left")
        if len(col.moves) > 1:  # many moves on one time axis: a thin line where each ended
            for m in result.moves[:-1]:
                for ax in (ax_f, ax_e, ax_v, ax_a):
                    ax.axvline(m.t_end, color="black", lw=0.6, alpha=0.4)
        ax_a.set_xlabel("position along the edge (mm)" if col.along_edge else "time (s)", fontsize=9)
        for r in range(4):
            ax = axes[r][c]
            ax.grid(True, alpha=0.3)
            ax.margins(x=0.02)
            ax.tick_params(labelsize=8)
            if c and shared[r]:
                ax.tick_params(labelleft=False)
            if r < 3:
                ax.tick_params(labelbottom=False)
    for r, (key, label) in enumerate((("force", "force (N)"), ("error", "setpoint − measured (N)"),
                                      ("velocity", "velocity (mm/s)"), ("angle", "angle (deg)"))):
        axes[r][0].set_ylabel(label, fontsize=9)
        if shared[r]:
            _floor_limits(axes[r][0], [a for per_col in rows_data[key] for a in per_col], FLOORS[key])
        else:
            for c, per_col in enumerate(rows_data[key]):
                _floor_limits(axes[r][c], per_col, FLOORS[key], clip=key == "velocity")
        handles, labels = _unique_legend(axes[r])
        if handles:
            axes[r][widest].legend(handles, labels, loc="best", fontsize=7.5, framealpha=0.85,
                                   ncol=2 if len(handles) > 2 else 1)
    for group, floor in ((twins, FLOORS["angle"]), (torque_twins, FLOORS["torque"])):
        values = [np.asarray(line.get_ydata(), dtype=float) for tw in group for line in tw.lines]
        for tw in group:
            _floor_limits(tw, values, floor)
    # the top row is headed by the moves; the others say what they show
    row_titles = (None, "force error in the task frame, and what the compiler predicted (grey)",
                  "tool velocity in the task frame (commanded dotted)", "orientation")
    for r, text in enumerate(row_titles):
        if text:
            axes[r][widest].set_title(text, fontsize=9.5)
    fig.savefig(path)
    plt.close(fig)
    return path


# ---- the columns -------------------------------------------------------------------------------

def _columns(result, tr, move, world) -> list[_Column]:
    t = tr["t"]
    present = [int(k) for k in dict.fromkeys(move.tolist())]
    if len(present) > MAX_COLUMNS:
        rows = np.arange(len(tr))
        return [_Column(rows, present, t, False, f"{len(present)} moves: {result.outcome}", "black")]
    out = []
    for k in present:
        rows = np.nonzero(move == k)[0]
        colour = _MOVE_COLOURS[k % len(_MOVE_COLOURS)]
        x, along = t[rows], False
        if world is not None and hasattr(world, "arc_length") and hasattr(world, "piece_at") \
                and len(rows) > 1 and float(np.nanmax(tr["distance"][rows])) > PATH_MOVE:
            x = np.array([world.arc_length((px, py)) for px, py in zip(tr["x"][rows], tr["y"][rows])])
            along = True
        out.append(_Column(rows, [k], x, along, _column_title(result, k), colour))
    return out


def _column_title(result, k: int) -> str:
    if k >= len(result.moves):
        return f"move {k + 1}"
    m = result.moves[k]
    outcome = m.outcome + (f' "{m.message}"' if m.outcome == "fail" and m.message else "")
    if m.fired_line is not None:
        why = f"{m.fired_line}: {m.fired_text}"
    else:
        why = m.message or ""
    head = f"move {k + 1} (line {m.line}): {outcome} after {m.t_end - m.t_start:.3g} s"
    return head + ("\n" + why if why else "")


def _widths(columns: list[_Column]) -> list[float]:
    """Each column's share of the width: its share of the ticks, at least MIN_SHARE."""
    if len(columns) == 1:
        return [1.0]
    ticks = [max(float(len(c.rows)), 1.0) for c in columns]
    shares = [max(n / sum(ticks), MIN_SHARE) for n in ticks]
    return [s / sum(shares) for s in shares]


def _wrap_titles(columns: list[_Column], widths: list[float]) -> None:
    for col, w in zip(columns, widths):
        chars = max(18, int(w * 120))
        col.title = "\n".join(textwrap.fill(line, chars) for line in col.title.split("\n"))


def _shade_pieces(world, col: _Column, axes) -> None:
    """Shade the convex and concave pieces of the edge in a column drawn against position."""
    lo, hi = float(np.min(col.x)), float(np.max(col.x))
    for piece in getattr(world, "pieces", ()):
        s0, s1 = piece.s0, piece.s0 + piece.length
        if s1 < lo or s0 > hi:
            continue
        kind = world.piece_at(0.5 * (s0 + s1))
        shade = _PIECE_SHADES.get(kind)
        for ax in axes:
            if shade:
                ax.axvspan(max(s0, lo), min(s1, hi), color=shade, alpha=0.8, lw=0, zorder=0)
        axes[0].annotate(kind, (0.5 * (max(s0, lo) + min(s1, hi)), 1.0),
                         xycoords=("data", "axes fraction"), xytext=(0, -3),
                         textcoords="offset points", ha="center", va="top", fontsize=7.5,
                         color="#555555")


def _floor_limits(ax, arrays, floor: float, clip: bool = False) -> None:
    """Y limits around the data, at least ``floor`` wide (noise is not stretched into a signal);
    ``clip``: look at the 0.5–99.5 % of the data, so a one-tick spike does not flatten the rest."""
    finite = [a[np.isfinite(a)] for a in arrays if a is not None and len(a)]
    finite = [a for a in finite if a.size]
    if not finite:
        ax.set_ylim(-0.5 * floor, 0.5 * floor)
        return
    data = np.concatenate(finite)
    lo, hi = (np.percentile(data, [0.5, 99.5]) if clip else (np.min(data), np.max(data)))
    if hi - lo < floor:
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 0.5 * floor, mid + 0.5 * floor
    pad = 0.08 * (hi - lo)
    ax.set_ylim(lo - pad, hi + pad)


def _unique_legend(row_axes):
    handles, labels = [], []
    for ax in row_axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels and not lab.startswith("_"):
                handles.append(h)
                labels.append(lab)
    return handles, labels


# ---- the rows ----------------------------------------------------------------------------------

_DIR_COLOURS = {"x": "#1f77b4", "y": "#d62728"}


def _force_dirs(plan, tr, col: _Column, move) -> list[str]:
    """The translations in force mode in this column (or, without a plan, those that vary)."""
    out = []
    for d, name in (("x", "fx"), ("y", "fy")):
        if plan is not None:
            if np.any(_rows_in_mode(plan, move[col.rows], d, "force")):
                out.append(d)
        elif np.ptp(tr[name][col.rows]) > 0.05:
            out.append(d)
    return out


def _draw_forces(ax, tr, col: _Column, move, plan) -> list:
    drawn = []
    shown = set(_force_dirs(plan, tr, col, move))
    for d, name in (("x", "fx"), ("y", "fy")):
        f = tr[name][col.rows]
        if d not in shown and np.ptp(f) <= 0.05 and abs(float(np.mean(f))) <= 0.05:
            continue
        ax.plot(col.x, f, color=_DIR_COLOURS[d], lw=1.2, label=f"{d} force (measured)")
        drawn.append(f)
        if d in shown:
            sp = np.where(_rows_in_mode(plan, move[col.rows], d, "force"), tr[f"sp_{d}"][col.rows], np.nan) \
                if plan is not None else tr[f"sp_{d}"][col.rows]
            ax.plot(col.x, sp, color=_DIR_COLOURS[d], lw=1.0, ls="--", label=f"{d} force setpoint")
            drawn.append(sp)
    return drawn


def _draw_torque(ax, tr, col: _Column, move, plan, twins: list, last: bool) -> None:
    """The az torque on the force row's right axis, when az is force-controlled or it varies."""
    mz = tr["mz"][col.rows]
    controlled = plan is not None and np.any(_rows_in_mode(plan, move[col.rows], "az", "force"))
    if not controlled and np.ptp(tr["mz"]) <= 0.5:
        return
    twin = ax.twinx()
    twin.plot(col.x, mz, color="#7f7f7f", lw=0.9, alpha=0.9)
    twin.tick_params(axis="y", colors="#7f7f7f", labelsize=8, labelright=last, right=last)
    if last:
        twin.set_ylabel("az torque (N·mm)", color="#7f7f7f", fontsize=9)
    ax.plot([], [], color="#7f7f7f", lw=0.9, label="az torque (right axis)")  # legend entry
    twins.append(twin)


def _best_prediction(direction_plan) -> tuple[Optional[float], Optional[float], str]:
    """(low, high, what) of the predicted steady force error of a direction, from the plan."""
    pred = getattr(direction_plan, "predictions", None) or {}
    paper = pred.get("arc_force_error")
    best = next((pred[k] for k in ("arc_peak_force_error", "arc_force_error_model",
                                   "arc_force_error_with_lag") if pred.get(k) is not None), None)
    if paper is not None or best is not None:
        values = [v for v in (paper, best) if v is not None]
        return min(values), max(values), "arc"
    if pred.get("moving_world_force_error") is not None:
        v = pred["moving_world_force_error"]
        return v, v, "steady"
    if pred.get("limit_cycle_bound") is not None:
        v = 0.5 * pred["limit_cycle_bound"]
        return -v, v, "cycle"
    return None, None, ""


def _draw_force_error(ax, tr, col: _Column, move, plan, world) -> list:
    drawn = []
    for d in _force_dirs(plan, tr, col, move):
        f, sp = tr[f"f{d}"][col.rows], tr[f"sp_{d}"][col.rows]
        error = sp - f
        if plan is not None:
            error = np.where(_rows_in_mode(plan, move[col.rows], d, "force"), error, np.nan)
        ax.plot(col.x, error, color=_DIR_COLOURS[d], lw=1.1, label=f"{d} force error")
        drawn.append(error)
        if plan is None:
            continue
        for k in col.moves:
            if k >= len(plan.sequence) or d not in plan.sequence[k].directions:
                continue
            lo, hi, kind = _best_prediction(plan.sequence[k].directions[d])
            if lo is None:
                continue
            rows = move[col.rows] == k
            x = col.x[rows]
            if kind == "arc" and col.along_edge and world is not None:
                sign = np.array([{"convex": 1.0, "concave": -1.0}.get(world.piece_at(s), 0.0) for s in x])
                ax.fill_between(x, sign * lo, sign * hi, color="#404040", alpha=0.45, lw=0, step="mid",
                                zorder=3, label=f"predicted on the arcs: ±{lo:.2f}…{hi:.2f} N")
                drawn.append(np.concatenate([sign * lo, sign * hi]))
            elif kind == "arc":
                ax.axhspan(lo, hi, color="#555555", alpha=0.2, lw=0,
                           label=f"predicted on the arcs: {lo:.2f}…{hi:.2f} N")
            elif kind == "steady":
                ax.plot(x, np.full(len(x), lo), color="#555555", lw=1.5, ls="--",
                        label=f"predicted steady error v0/K_vx = {lo:.2f} N")
                drawn.append(np.array([lo]))
            else:
                ax.fill_between(x, lo, hi, color="#555555", alpha=0.2, lw=0,
                                label=f"limit-cycle bound ±k0·Δx/2 = ±{hi:.2f} N")
                drawn.append(np.array([lo, hi]))
    ax.axhline(0.0, color="black", lw=0.6)
    return drawn


def _draw_velocities(ax, tr, col: _Column) -> list:
    drawn = []
    for d, cmd, meas in (("x", "vx", "mvx"), ("y", "vy", "mvy")):
        c, m = tr[cmd][col.rows], tr[meas][col.rows]
        if np.ptp(c) < 1e-9 and np.ptp(m) < 1e-3 and abs(c[0]) < 1e-9:
            continue
        ax.plot(col.x, m, color=_DIR_COLOURS[d], lw=1.2, label=f"{d} velocity (measured)")
        ax.plot(col.x, c, color=_DIR_COLOURS[d], lw=0.9, ls=":", label=f"{d} velocity (commanded)")
        drawn += [m, c]
    return drawn


def _draw_angles(ax, tr, col: _Column, twins: list, last: bool) -> list:
    deg = 180.0 / math.pi
    frame, tool = tr["tf_az"][col.rows] * deg, tr["az"][col.rows] * deg
    ax.plot(col.x, frame, color="#2ca02c", lw=1.4, label="task frame az")
    ax.plot(col.x, tool, color="#9467bd", lw=1.0, ls="--", label="tool az")
    theta = tr["theta"][col.rows] * deg
    if np.any(np.abs(tr["theta"]) > 1e-9):  # the tracking estimate, on its own (right) axis
        twin = ax.twinx()
        twin.plot(col.x, theta, color="#ff7f0e", lw=0.9, alpha=0.9, label="tracking estimate θ (right)")
        twin.tick_params(axis="y", colors="#ff7f0e", labelsize=8, labelright=last, right=last)
        if last:
            twin.set_ylabel("θ (deg)", color="#ff7f0e", fontsize=9)
        ax.plot([], [], color="#ff7f0e", lw=0.9, label="tracking estimate θ (right)")  # legend entry
        twins.append(twin)
    return [frame, tool]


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


def _rows_in_mode(plan, move, d, mode) -> np.ndarray:
    flags = np.array([m.directions[d].mode == mode if d in m.directions else False
                      for m in plan.sequence] + [False])
    return flags[np.clip(move, 0, len(flags) - 1)]
