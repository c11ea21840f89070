# plot3d.py - the picture of a spatial run: two views of the path, six wrench components, twists, angles
"""``ctl run --plot`` for a spatial run (six directions).

Five panels, time on the x axis of all but the first:

* the path of the tool tip in two views — from above (x–y) and from the side (x–z; y–z for a
  path along y with no workpiece section to draw) — with the workpiece outline when the
  backend describes one (``backend.geometry()``: polylines in mm of the tool's start frame,
  keyed ``"top"``/``"side"``), and each move's end marked;
* the measured force in the task frame (``fx fy fz``) with the setpoint of each force direction
  dashed;
* the measured moments in the task frame (``mx my mz``), setpoints dashed;
* the commanded translational velocities of the task frame (``vx vy vz``);
* the orientation of the task frame and of the tool (the fixed-axis angles, in degrees); an axis
  whose range is below 0.01° is drawn with a fixed ±0.01° span so float noise does not read
  as motion.

Vertical lines mark where each move ended, labelled with its outcome at the top of the panel.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from ..space import SPATIAL

__all__ = ["plot_spatial_run"]

_COLOURS = {"x": "#1f77b4", "y": "#d62728", "z": "#2ca02c"}
_DEG = 180.0 / math.pi


def plot_spatial_run(result, path: str, plan=None, *, backend=None, title: Optional[str] = None) -> str:
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    tr = result.trace
    t = tr["t"]
    fig = plt.figure(figsize=(12, 10), constrained_layout=True)
    grid = fig.add_gridspec(4, 2, height_ratios=[1.3, 1, 1, 1])
    top, side = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    forces = fig.add_subplot(grid[1, :])
    moments = fig.add_subplot(grid[2, :], sharex=forces)
    lower = grid[3, :].subgridspec(1, 2)
    velocities = fig.add_subplot(lower[0, 0], sharex=forces)
    angles = fig.add_subplot(lower[0, 1], sharex=forces)
    geometry = {}
    if backend is not None and hasattr(backend, "geometry"):
        try:
            geometry = backend.geometry() or {}
        except Exception:  # a picture must not fail on a backend's description
            geometry = {}
    _draw_view(top, tr, "x", "y", geometry.get("top"), result, "from above")
    _draw_view(side, tr, side_axis(tr, geometry.get("side")), "z", geometry.get("side"), result, "from the side")
    translations, rotations = SPATIAL.translations, SPATIAL.rotations
    _draw_components(forces, tr, t, tuple(map(SPATIAL.wrench_column, translations)), translations,
                     "force in the task frame, N", plan)
    _draw_components(moments, tr, t, tuple(map(SPATIAL.wrench_column, rotations)), rotations,
                     "moment about the frame origin, N·mm", plan)
    for col, d in (("vx", "x"), ("vy", "y"), ("vz", "z")):
        velocities.plot(t, tr[col], color=_COLOURS[d], lw=1.0, label=f"commanded v{d}")
    velocities.set_ylabel("mm/s")
    velocities.set_title("velocity of the task frame", fontsize=9)
    velocities.legend(fontsize=7, loc="upper right")
    for k, d in enumerate(rotations):
        colour = list(_COLOURS.values())[k]
        angles.plot(t, tr[f"tf_{d}"] * _DEG, color=colour, lw=1.2, label=f"frame {d}")
        angles.plot(t, tr[d] * _DEG, color=colour, lw=0.8, ls="--", label=f"tool {d}")
    both = np.concatenate([tr[c] for d in rotations for c in (f"tf_{d}", d)]) * _DEG
    if both.size and float(np.ptp(both)) < 0.01:
        mid = float(np.mean(both))
        angles.set_ylim(mid - 0.01, mid + 0.01)
    angles.set_ylabel("deg")
    angles.set_title("orientation (fixed-axis angles)", fontsize=9)
    angles.legend(fontsize=7, loc="upper right", ncol=2)
    for ax in (forces, moments, velocities, angles):
        _move_marks(ax, result, t)
        ax.grid(True, alpha=0.3)
    velocities.set_xlabel("t, s")
    angles.set_xlabel("t, s")
    name = title or (plan.source if plan is not None else "run")
    fig.suptitle(f"{name}: {result.outcome} — {result.message}", fontsize=10)
    out = path if path.lower().endswith(".png") else path + ".png"
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def side_axis(tr, outline) -> str:
    """The horizontal axis of the side view: ``x``, or ``y`` for a path mostly along y when
    there is no workpiece section to draw (a built-in world's is an x–z section)."""
    if outline or not len(tr["t"]):
        return "x"
    return "y" if float(np.ptp(tr["y"])) > float(np.ptp(tr["x"])) else "x"


def _draw_view(ax, tr, a: str, b: str, outline, result, label: str) -> None:
    if outline:
        for line in outline:
            pts = np.asarray(line, dtype=float)
            if pts.ndim == 2 and pts.shape[1] >= 2:
                ax.plot(pts[:, 0], pts[:, 1], color="0.55", lw=1.5)
    ax.plot(tr[a], tr[b], color="#1f77b4", lw=1.2, label="tool tip")
    ends = _move_end_rows(result, len(tr))
    if ends:
        ax.plot(tr[a][ends], tr[b][ends], "o", color="#ff7f0e", ms=4, label="move ends")
    ax.set_xlabel(f"{a}, mm")
    ax.set_ylabel(f"{b}, mm")
    ax.set_title(f"path of the tool tip, {label}", fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")


def _draw_components(ax, tr, t, columns, dirs, title: str, plan) -> None:
    for col, d in zip(columns, dirs):
        colour = _COLOURS[d[-1]]
        ax.plot(t, tr[col], color=colour, lw=1.0, label=col)
        # the setpoint column holds a force only in the moves that control `d` in force
        rows = _force_rows(tr, d, plan)
        if rows.any():
            ax.plot(t, np.where(rows, tr[f"sp_{d}"], np.nan), color=colour, lw=0.8, ls="--",
                    label=f"setpoint {d}")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper right", ncol=2)


def _force_rows(tr, d: str, plan) -> np.ndarray:
    """The rows of the trace where direction ``d`` is force-controlled (from the plan)."""
    if plan is None:
        return np.zeros(len(tr), dtype=bool)
    moves = tr["move"].astype(int)
    forced = np.array([m.directions[d].mode == "force" if d in m.directions else False
                       for m in plan.sequence] or [False])
    inside = (moves >= 0) & (moves < len(forced))
    out = np.zeros(len(tr), dtype=bool)
    out[inside] = forced[moves[inside]]
    return out


def _move_end_rows(result, n: int) -> list[int]:
    marks = getattr(result.trace, "marks", {}) or {}
    return sorted(i for i in marks if 0 <= i < n)


def _move_marks(ax, result, t) -> None:
    marks = getattr(result.trace, "marks", {}) or {}
    for i, text in sorted(marks.items()):
        if 0 <= i < len(t):
            ax.axvline(t[i], color="0.6", lw=0.8, ls=":")
            ax.annotate(text, (t[i], 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                        rotation=90, va="top", ha="right", color="0.35")
