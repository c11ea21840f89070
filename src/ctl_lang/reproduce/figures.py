# figures.py - PNG figures like the paper's: position step, force steps and approaches, contour, insertion
"""The figures of ``ctl reproduce``, drawn from the runs' traces with matplotlib (Agg).

* ``position_step.png`` — the position loop's step response against h(s) (paper Fig. 9);
* ``force_pi.png`` — force steps and approach responses for the PI at 100, 71 and 50 % of the
  designed gains, with the linear model dashed (Fig. 10 A and B);
* ``contour_error.png`` — the force error along the contour at 10 and 20 mm/s with the error
  eq. 25 predicts on the arcs (Fig. 12);
* ``insertion_map.png`` — which start tilts and offsets the peg-in-hole completes (§5.3);
* ``properties.png`` — moving workpiece with and without feedforward, a step disturbance in the
  actuation, and the static limit cycle of a finite position resolution (§3.2-3.6);
* ``loops.png`` — Bode and Nyquist plots of the designed loops (the compiler's discrete model,
  :mod:`.loops`) with their gain and phase margins;
* ``arm.png`` — the spatial rows on ``arm point`` and ``arm ur5e``: force step, contour error,
  insertion map, the arm's coupling figure (drawn by :func:`.spatial.write_figure`).

Beside every figure, ``NAME.csv`` holds the data drawn in it (one row per point: panel, series,
axis labels, x, y), so a number read off a figure can be checked. A figure whose runs are
missing is skipped; :func:`write_figures` returns the files written.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import claims as cl
from . import theory
from .analysis import contact_time

__all__ = ["write_figures", "figure_data"]

COLORS = {100: "#1f4e9c", 71: "#d1731c", 50: "#3a9a4a"}
DPI = 110


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                         "axes.spines.top": False, "axes.spines.right": False})
    return plt


def _get(runs, key):
    d = runs.get(key)
    return d if d is not None and d.ok and d.trace else None


def _position_step(runs, folder: Path):
    data = _get(runs, cl.POSITION_STEP.key)
    if data is None:
        return None
    plt = _plt()
    rise, step, middle = cl._position_step(data)
    t, y = data.trace["t"] - middle, (data.trace["y"] - data.trace["y"][0]) / step
    robot = cl._robot(data)
    tt = np.linspace(0, 1.5, 600)
    model = theory.position_step_response(tt, robot["omega"], robot["zeta"])
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(t, y, "o", color=COLORS[100], ms=3.2, label="simulated tool position (50 Hz samples)")
    ax.plot(tt, model, "-", color="0.25", lw=1.0, label=f"h(s), ζ {robot['zeta']:g}, ω {robot['omega']:g} rad/s")
    ax.axhline(0.9, color="0.6", lw=0.8, ls=":")
    ax.axvline(0.24, color="#b22", lw=0.8, ls=":", label="paper: 90 % at 0.24 s")
    ax.plot([rise], [0.9], "o", color=COLORS[100], ms=5)
    ax.annotate(f"90 % at {rise:.3f} s", (rise, 0.9), xytext=(rise + 0.12, 0.72),
                arrowprops=dict(arrowstyle="->", lw=0.8))
    ax.set_xlim(-0.05, 1.5)
    ax.set_xlabel("time after the setpoint step (s)")
    ax.set_ylabel(f"position / step ({step:.0f} mm)")
    ax.set_title("Position step of the identified position loop (paper Fig. 9)")
    _legend(ax, loc="lower right", fontsize=8)
    return _save(fig, folder, "position_step.png")


def _force_pi(runs, folder: Path):
    steps = {g: _get(runs, cl._step_run(g).key) for g in cl.GAINS}
    approaches = {g: _get(runs, cl._approach_run(g).key) for g in cl.GAINS}
    if not any(steps.values()) and not any(approaches.values()):
        return None
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for g, data in steps.items():
        if data is None:
            continue
        t, fy = data.trace["t"] - data.trace["t"][0], data.trace["fy"]
        model = cl._model_loop(data, duration=float(t[-1]))
        a.plot(model.t, model.force, "--", color=COLORS[g], lw=0.9, alpha=0.8)
        rise = cl._force_step(data)[0]
        a.plot(t, fy, color=COLORS[g], lw=1.7, label=f"PI {g} %: 90 % at {rise:.2f} s")
    i_data = _get(runs, cl.I_STEP.key)
    if i_data is not None:
        t = i_data.trace["t"] - i_data.trace["t"][0]
        rise = cl._force_step(i_data)[0]
        a.plot(t, i_data.trace["fy"], color="0.45", lw=1.2, label=f"I (designed): 90 % at {rise:.2f} s")
    a.axhline(cl.F_D, color="0.5", lw=0.8, ls=":")
    a.axhline(0.9 * cl.F_D, color="0.7", lw=0.6, ls=":")
    a.set_xlim(0, 1.5)
    a.set_xlabel("time (s)")
    a.set_ylabel("contact force (N)")
    a.set_title("A. Force step, 15 N at 3 N/mm (dashed: linear model)")
    _legend(a, loc="lower right", fontsize=7.5)
    for g, data in approaches.items():
        if data is None:
            continue
        t, fy = data.trace["t"], data.trace["fy"]
        speed, over, tc = cl._approach(data)
        if not math.isfinite(tc):
            continue
        model = cl._model_loop(data, gap=60.0, duration=float(t[-1] - t[0]))
        mc = contact_time(model.t, model.force)
        b.plot(model.t - mc, model.force, "--", color=COLORS[g], lw=0.9, alpha=0.8)
        b.plot(t - tc, fy, color=COLORS[g], lw=1.7,
               label=f"PI {g} %: {speed:.0f} mm/s, overshoot {100 * over:.0f} %")
    b.axhline(cl.F_D, color="0.5", lw=0.8, ls=":")
    b.axhline(1.2 * cl.F_D, color="#b22", lw=0.8, ls=":", label="paper: below +20 %")
    b.set_xlim(-0.3, 1.5)
    b.set_xlabel("time after first contact (s)")
    b.set_title("B. Approach: collision at the steady approach speed")
    _legend(b, loc="lower right", fontsize=7.5)
    fig.suptitle("PI force control at 100, 71 and 50 % of the designed gains (paper Fig. 10)",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, folder, "force_pi.png")


def _contour(runs, folder: Path, quick: bool):
    panels = [(v, _get(runs, cl._contour_run(v, quick).key)) for v in cl.CONTOUR_SPEEDS]
    panels = [(v, d) for v, d in panels if d is not None]
    if not panels:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.9 * len(panels)), squeeze=False)
    for n, (ax, (speed, data)) in enumerate(zip(axes[:, 0], panels)):
        world = cl.contour_world(data)
        profile = cl.contour_profile(data)
        predictions = cl._force_direction(data)["predictions"]
        predicted = predictions.get("arc_force_error", math.nan)
        with_lag = predictions.get("arc_force_error_with_lag", math.nan)
        for piece in world.pieces:
            if piece.kind != "arc":
                continue
            convex = piece.sweep > 0
            ax.axvspan(piece.s0, piece.s0 + piece.length, color="#e8eef8" if convex else "#f8ece4", lw=0)
            sign = -1.0 if convex else 1.0
            first = piece is next(p for p in world.pieces if p.kind == "arc")
            ax.hlines(sign * predicted, piece.s0, piece.s0 + piece.length, color="#b22", lw=1.0, ls="--",
                      label="eq. 25: v²/(r·K_f·K_tr)" if first else None)
            if math.isfinite(with_lag):  # eq. 25 plus the position loop's lag 2ζ/ωp
                ax.hlines(sign * with_lag, piece.s0, piece.s0 + piece.length, color="#222", lw=1.0,
                          ls=":", label="with the loop's lag: v²/(r·K_f)·(1/K_tr + 2ζ/ωp)" if first else None)
        ax.plot(profile["s"], profile["error"], color=COLORS[100], lw=1.0)
        errors = cl.contour_arc_errors(data)
        text = ", ".join(f"{e:+.2f}" for e in errors)
        ax.set_title(f"{'AB'[n]}. v = {speed} mm/s: mean arc errors {text} N (eq. 25 ±{predicted:.2f} N, "
                     f"with lag ±{with_lag:.2f} N)", fontsize=9, loc="left")
        if n == 0:
            _legend(ax, loc="lower left", fontsize=7.5, ncol=2)
        ax.axhline(0, color="0.5", lw=0.6)
        ax.set_ylabel("F − F_d (N)")
        lim = max(1.0, 2.2 * predicted)
        ax.set_ylim(-lim, lim)
        for piece in world.pieces:
            if piece.kind == "arc":
                ax.text(piece.s0 + 0.5 * piece.length, 0.92 * lim, "convex" if piece.sweep > 0 else "concave",
                        ha="center", va="top", fontsize=7, color="0.35")
        ax.set_xlim(0, world.length)
    axes[-1, 0].set_xlabel("position along the edge (mm)")
    fig.suptitle("Contour tracking, PI kp 0.75 ki 8.3 /s, 0.32 mm/N, tracking I 1 /s (paper Fig. 12)",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, folder, "contour_error.png")


def _insertion(runs, folder: Path, quick: bool):
    tilts, offsets = cl.insertion_grid(quick)
    cells = [(a, o, _get(runs, cl.insertion_key(a, o))) for a in tilts for o in offsets]
    if not any(d for _, _, d in cells):
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    styles = {"done": ("o", "#3a9a4a", "inserted"), "jammed": ("X", "#c23", 'fail "jammed"'),
              "timeout": ("v", "#d1731c", 'fail "timeout"'), "fail": ("P", "#7a1f5c", "failed otherwise"),
              "stopped": ("s", "#888", "safe stop"), None: ("s", "#ccc", "did not run")}
    shown = set()
    for a, o, d in cells:
        kind = d.outcome if d is not None else None
        if kind == "fail":  # the program's own fail message tells a jam from a timeout
            kind = next((m for m in ("jammed", "timeout") if m in (d.message or "")), "fail")
        marker, color, label = styles.get(kind, styles["stopped"])
        ax.scatter([a], [o], marker=marker, s=120, color=color,
                   label=label if label not in shown else None, edgecolor="white", lw=0.6)
        shown.add(label)
    ax.axvspan(-3, 3, color="#e6f2e6", zorder=0, lw=0, label="paper: succeeds up to ±3°")
    ax.set_xticks(list(tilts))
    ax.set_yticks(list(offsets))
    ax.set_xlabel("start tilt (deg)")
    ax.set_ylabel("start offset (mm)")
    ax.set_xlim(min(tilts) - 0.7, max(tilts) + 0.7)
    ax.set_ylim(min(offsets) - 0.35, max(offsets) + 0.35)
    ax.set_title("Peg-in-hole, 30 mm peg, 0.1 mm clearance: outcome by start pose (§5.3)")
    _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=4, fontsize=7.5, frameon=False)
    fig.tight_layout()
    return _save(fig, folder, "insertion_map.png")


def _properties(runs, folder: Path):
    moving, ff = _get(runs, cl.MOVING.key), _get(runs, cl.MOVING_FF.key)
    dist, cycle = _get(runs, cl.DISTURBED.key), _get(runs, cl.STATIC_RES.key)
    if not any((moving, ff, dist, cycle)):
        return None
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    a, b, c = axes
    for data, label, color in ((moving, "no feedforward", COLORS[71]), (ff, "feedforward v0", COLORS[100])):
        if data is not None:
            a.plot(data.trace["t"], data.trace["fy"], color=color, lw=1.5, label=label)
    if moving is not None:
        predicted = cl._force_direction(moving)["predictions"].get("moving_world_force_error", math.nan)
        a.axhline(cl.F_D - predicted, color="#b22", lw=0.8, ls="--", label="F_d − v0/K_vx")
    a.axhline(cl.F_D, color="0.5", lw=0.6, ls=":")
    a.set_title(f"A. Wall moving away at {cl.V0:g} mm/s (§3.2, 3.5)", fontsize=9, loc="left")
    a.set_xlabel("time (s)")
    a.set_ylabel("contact force (N)")
    _legend(a, fontsize=7.5, loc="lower right")
    if dist is not None:
        b.plot(dist.trace["t"], dist.trace["fy"], color=COLORS[100], lw=1.5)
        at = float(dict(cl.DISTURBED.overrides).get("disturbance_at", "1.5 s").split()[0])
        b.axvline(at, color="0.5", lw=0.8, ls=":")
        b.annotate(f"{cl.DISTURBANCE:g} N step in the actuation", (at, cl.F_D), xytext=(at + 0.3, cl.F_D * 0.55),
                   fontsize=7.5, arrowprops=dict(arrowstyle="->", lw=0.8))
    b.axhline(cl.F_D, color="0.5", lw=0.6, ls=":")
    b.set_title("B. Step disturbance force (§3.3.2)", fontsize=9, loc="left")
    b.set_xlabel("time (s)")
    if cycle is not None:
        t, fy = cycle.trace["t"], cycle.trace["fy"]
        bound = cl.RESOLUTION * 1.0 / cl._force_direction(cycle)["compliance"]
        c.plot(t, fy, color=COLORS[100], lw=1.0)
        c.axhspan(cl.F_D - bound / 2, cl.F_D + bound / 2, color="#f8ece4", lw=0,
                  label=f"±k0·Δx/2 (k0·Δx = {bound:.2f} N)")
        c.set_ylim(cl.F_D - 1.5 * bound, cl.F_D + 1.5 * bound)
        c.set_xlim(1.0, t[-1])
        _legend(c, fontsize=7.5, loc="lower right")
    c.set_title(f"C. Static contact, resolution {cl.RESOLUTION:g} mm (§3.6)", fontsize=9, loc="left")
    c.set_xlabel("time (s)")
    fig.tight_layout()
    return _save(fig, folder, "properties.png")


def _legend(ax, **options) -> None:
    """A legend, when the panel has labelled lines (panels of missing runs have none)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**options)


def _loops(runs, folder: Path, quick: bool):
    """Bode and Nyquist plots of the designed loops, with the margins of the compiler's model."""
    from .loops import loop_response

    chosen = []
    for label, key, move, d, kind in (
            ("force PI, designed (kp 1, ki ωp)", cl._step_run(100).key, -1, "y", "force"),
            ("force PI at 50 %", cl._step_run(50).key, -1, "y", "force"),
            ("force I, designed (ki ωp/2)", cl.I_STEP.key, -1, "y", "force"),
            ("contour force PI (kp 0.75, ki 8.3 /s)", cl._contour_run(10, quick).key, -1, "y", "force"),
            ("contour tracking I (ki 1 /s)", cl._contour_run(10, quick).key, -1, "az", "track")):
        data = _get(runs, key)
        if data is None:
            continue
        direction = cl._force_direction(data, move, d)
        if not direction.get("law"):
            continue
        chosen.append((loop_response(direction["law"], cl._robot(data), kind, label),
                       direction.get("predictions", {}).get("stability", {}).get("gain_margin")))
    if not chosen:
        return None
    plt = _plt()
    fig = plt.figure(figsize=(11, 6.2))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.35, 1.0))
    mag, phase, nyq = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[:, 1])
    palette = ("#1f4e9c", "#3a9a4a", "#d1731c", "#b22", "#7a1f5c")
    for (resp, plan_gm), colour in zip(chosen, palette):
        gm = "∞" if not math.isfinite(resp.gain_margin) else f"{resp.gain_margin:.2f}"
        label = f"{resp.label}: gain margin {gm}, phase margin {resp.phase_margin:.0f}°"
        mag.semilogx(resp.w, 20 * np.log10(np.abs(resp.L)), color=colour, lw=1.4, label=label)
        phase.semilogx(resp.w, np.degrees(np.unwrap(np.angle(resp.L))), color=colour, lw=1.4)
        if math.isfinite(resp.crossover):
            mag.plot([resp.crossover], [0.0], "o", color=colour, ms=4)
            phase.plot([resp.crossover], [resp.phase_margin - 180.0], "o", color=colour, ms=4)
        if math.isfinite(resp.phase_crossover):
            mag.plot([resp.phase_crossover], [-20 * math.log10(resp.gain_margin)], "s", color=colour, ms=4)
        nyq.plot(resp.L.real, resp.L.imag, color=colour, lw=1.4)
    mag.axhline(0.0, color="0.4", lw=0.8)
    mag.set_ylabel("|L| (dB)")
    mag.set_ylim(-40, 40)
    mag.set_title(r"Open loop $L(e^{j\omega T})$ of the designed loops at 50 Hz (dots: gain "
                  "crossover, squares: −180°)", fontsize=9, loc="left")
    mag.legend(fontsize=6.8, loc="lower left", framealpha=0.9)
    phase.axhline(-180.0, color="0.4", lw=0.8)
    phase.set_ylabel("phase (deg)")
    phase.set_xlabel("ω (rad/s), up to the Nyquist frequency π/T")
    phase.set_ylim(-360, 0)
    theta = np.linspace(0, 2 * math.pi, 200)
    nyq.plot(np.cos(theta), np.sin(theta), color="0.6", lw=0.7, ls=":")
    nyq.plot([-1.0], [0.0], "x", color="black", ms=8, mew=1.5)
    nyq.annotate("−1", (-1.0, 0.0), xytext=(-1.25, 0.15), fontsize=8)
    nyq.set_xlim(-2.2, 1.0)
    nyq.set_ylim(-2.5, 0.7)
    nyq.set_aspect("equal", adjustable="box")
    nyq.set_xlabel("Re L")
    nyq.set_ylabel("Im L")
    nyq.set_title("Nyquist (ω > 0): the distance to −1 is the margin", fontsize=9, loc="left")
    fig.tight_layout()
    return _save(fig, folder, "loops.png")


def figure_data(fig) -> list[tuple]:
    """Every data series drawn in ``fig``: (panel, series, x label, y label, x, y) per point.

    Lines and markers in data coordinates, scatter points and horizontal segments (``hlines``);
    decoration in axes coordinates (``axhline``, spans) is not data and is left out.
    """
    from matplotlib.collections import LineCollection, PathCollection

    rows = []
    for n, ax in enumerate(fig.axes):
        panel = ax.get_title(loc="left") or ax.get_title() or f"panel {n + 1}"
        xl, yl = ax.get_xlabel(), ax.get_ylabel()
        series = []
        for k, line in enumerate(ax.get_lines()):
            if line.get_transform() != ax.transData:
                continue
            label = line.get_label()
            name = label if label and not label.startswith("_") else f"line {k + 1}"
            series.append((name, np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)))
        for k, coll in enumerate(ax.collections):
            label = coll.get_label()
            name = label if label and not label.startswith("_") else f"points {k + 1}"
            if isinstance(coll, PathCollection) and len(coll.get_offsets()):
                xy = np.asarray(coll.get_offsets(), float)
                series.append((name, xy[:, 0], xy[:, 1]))
            elif isinstance(coll, LineCollection):
                for seg in coll.get_segments():
                    seg = np.asarray(seg, float)
                    series.append((name, seg[:, 0], seg[:, 1]))
        for name, xs, ys in series:
            for x, y in zip(xs, ys):
                rows.append((panel, name, xl, yl, float(x), float(y)))
    return rows


def _write_csv(fig, path: Path) -> None:
    import csv

    with open(path, "w", encoding="utf-8", newline="") as f:
        out = csv.writer(f)
        out.writerow(("panel", "series", "x_label", "y_label", "x", "y"))
        for panel, name, xl, yl, x, y in figure_data(fig):
            out.writerow((panel, name, xl, yl, f"{x:.10g}", f"{y:.10g}"))


def _save(fig, folder: Path, name: str) -> str:
    fig.savefig(folder / name, dpi=DPI)
    _write_csv(fig, folder / (Path(name).stem + ".csv"))  # the data behind the figure
    import matplotlib.pyplot as plt

    plt.close(fig)
    return name


def write_figures(folder: Path, runs: dict, quick: bool) -> list[str]:
    """Draw every figure whose runs are present into ``folder``; returns the file names."""
    from .spatial import write_figure as spatial_figure  # arm.png: the spatial rows, both robots

    out = []
    for make in (lambda: _position_step(runs, folder), lambda: _force_pi(runs, folder),
                 lambda: _contour(runs, folder, quick), lambda: _insertion(runs, folder, quick),
                 lambda: _properties(runs, folder), lambda: _loops(runs, folder, quick),
                 lambda: spatial_figure(runs, folder, quick)):
        name = make()
        if name:
            out.append(name)
    return out
