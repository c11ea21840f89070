# figure.py - sweep.png: the success map of a sweep, its fail causes told apart
"""The picture of a sweep.

* two (or more) grid parameters: a heat map of the success rate over the first two (over the
  runs of each cell: seeds, draws and any further grid parameters), each cell marked with the
  cause that ended most of its failed runs (a parameter given one value is fixed, not an axis);
* one grid parameter: the success rate along it, with the share of each fail cause;
* sampled parameters: one histogram per parameter of the values drawn, stacked by outcome;
* neither (only noise repeats): the count of each outcome.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from pathlib import Path

from .results import SUCCESS, wilson_interval

__all__ = ["draw_map", "category"]

DONE_COLOR = "#3a9a4a"
CAUSE_COLORS = ("#c2362b", "#e08a1e", "#7b4fa8", "#2c6fb0", "#8c564b", "#d45fa0", "#555555", "#17becf")
CAUSE_MARKERS = ("X", "s", "^", "D", "v", "P", "*", "o")
DPI = 110


def category(row: dict) -> str:
    """``done``, or what ended the run otherwise (the fail message, the stop cause, ...)."""
    return SUCCESS if row["outcome"] == SUCCESS else (row.get("cause") or row["outcome"])


def _styles(rows) -> dict[str, tuple[str, str]]:
    """(colour, marker) of every category, the most frequent causes first."""
    causes = Counter(category(r) for r in rows if r["outcome"] != SUCCESS)
    styles = {SUCCESS: (DONE_COLOR, "o")}
    for i, (cause, _) in enumerate(causes.most_common()):
        styles[cause] = (CAUSE_COLORS[i % len(CAUSE_COLORS)], CAUSE_MARKERS[i % len(CAUSE_MARKERS)])
    return styles


def _label(spec) -> str:
    unit = spec.unit or ""
    return f"{spec.target.name} ({unit})" if unit else spec.target.name


def draw_map(sweep, rows: list[dict], path: Path) -> None:
    """Draw ``sweep.png`` for ``rows`` (any subset of the sweep's runs)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = _styles(rows)
    varied = [a for a in sweep.axes if len(a.values) > 1]  # one value: fixed, not an axis
    panels = (1 if varied else 0) + len(sweep.samples) or 1
    width = (6.8 if len(varied) >= 2 else 5.6) * (1 if varied else 0) + 4.6 * len(sweep.samples)
    fig, axes = plt.subplots(1, panels, figsize=(max(width, 5.6), 4.4), squeeze=False)
    axes = list(axes[0])
    if len(varied) >= 2:
        _heat_map(fig, axes.pop(0), sweep, varied, rows, styles)
    elif len(varied) == 1:
        _line(axes.pop(0), varied[0], rows, styles)
    for spec in sweep.samples:
        _histogram(axes.pop(0), spec, rows, styles)
    if not varied and not sweep.samples:
        _counts(axes.pop(0), rows, styles)
    done = sum(1 for r in rows if r["outcome"] == SUCCESS)
    low, high = wilson_interval(done, len(rows))
    fig.suptitle(f"{Path(sweep.program.path).name}: {done}/{len(rows)} runs done "
                 f"({100 * done / len(rows):.0f} %, 95 % interval {100 * low:.0f}-{100 * high:.0f} %)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _cells(rows, names):
    cells = defaultdict(list)
    for r in rows:
        cells[tuple(r[n] for n in names)].append(r)
    return cells


def _heat_map(fig, ax, sweep, varied, rows, styles) -> None:
    import numpy as np

    ax_x, ax_y = varied[0], varied[1]
    xs, ys = list(ax_x.values), list(ax_y.values)
    cells = _cells(rows, [ax_x.target.name, ax_y.target.name])
    rate = np.full((len(ys), len(xs)), np.nan)
    for (x, y), members in cells.items():
        rate[ys.index(y), xs.index(x)] = sum(r["outcome"] == SUCCESS for r in members) / len(members)
    # cells on index positions, labelled with the values (a list need not be evenly spaced)
    # white (nothing succeeds) to green (everything does): the cause markers stay visible
    image = ax.imshow(rate, origin="lower", cmap="Greens", vmin=-0.15, vmax=1.0, aspect="auto")
    colorbar = fig.colorbar(image, ax=ax, fraction=0.05, pad=0.02, ticks=[0, 0.25, 0.5, 0.75, 1])
    colorbar.ax.set_yticklabels(["0", "25 %", "50 %", "75 %", "100 %"])
    colorbar.set_label("success rate")
    shown = set()
    for (x, y), members in cells.items():
        failed = Counter(category(r) for r in members if r["outcome"] != SUCCESS)
        if not failed:
            continue
        cause = failed.most_common(1)[0][0]
        color, marker = styles[cause]
        ax.scatter([xs.index(x)], [ys.index(y)], marker=marker, s=60, color=color, edgecolor="black",
                   linewidth=0.5, label=cause if cause not in shown else None, zorder=3)
        shown.add(cause)
    ax.set_xlabel(_label(ax_x))
    ax.set_ylabel(_label(ax_y))
    _ticks(ax.set_xticks, xs)
    _ticks(ax.set_yticks, ys)
    over = [a.target.name for a in varied[2:]]
    over += [s.target.name for s in sweep.samples]
    if sweep.seeds > 1:
        over.append(f"{sweep.seeds} noise seeds")
    extra = f", over {', '.join(over)}" if over else ""
    ax.set_title(f"success by {ax_x.target.name} and {ax_y.target.name}{extra}\n"
                 "(marker: the cause of most failures in the cell)", fontsize=9)
    if shown:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=min(4, len(shown)),
                  fontsize=8, frameon=False)


def _ticks(set_ticks, values, most: int = 13) -> None:
    """Ticks at the cells, at most ``most`` of them, labelled with their values."""
    step = max(1, math.ceil(len(values) / most))
    where = list(range(0, len(values), step))
    set_ticks(where, [f"{values[i]:.4g}" for i in where])


def _line(ax, axis, rows, styles) -> None:
    xs = list(axis.values)
    cells = _cells(rows, [axis.target.name])
    present = [x for x in xs if (x,) in cells]
    for cat, (color, marker) in styles.items():
        share = [sum(category(r) == cat for r in cells[(x,)]) / len(cells[(x,)]) for x in present]
        if not any(share):
            continue
        done = cat == SUCCESS
        ax.plot(present, share, color=color, marker=marker, lw=2.0 if done else 1.2,
                ls="-" if done else "--", ms=5, label="done" if done else cat)
    if any(len(cells[(x,)]) > 1 for x in present):
        bands = [wilson_interval(sum(r["outcome"] == SUCCESS for r in cells[(x,)]), len(cells[(x,)]))
                 for x in present]
        ax.fill_between(present, [b[0] for b in bands], [b[1] for b in bands], color=DONE_COLOR,
                        alpha=0.15, lw=0, label="95 % interval")
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel(_label(axis))
    ax.set_ylabel("share of runs")
    per_point = max(len(cells[(x,)]) for x in present) if present else 0
    ax.set_title(f"outcome along {axis.target.name}" + (f", {per_point} runs per value" if per_point > 1 else ""),
                 fontsize=9)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)


def _histogram(ax, spec, rows, styles) -> None:
    import numpy as np

    name = spec.target.name
    values = [r[name] for r in rows if r.get(name) is not None and math.isfinite(r[name])]
    if not values:
        return
    edges = np.histogram_bin_edges(values, bins=min(30, max(5, int(math.sqrt(len(values))))))
    stacks, colors, labels = [], [], []
    for cat, (color, _) in styles.items():
        chosen = [r[name] for r in rows if category(r) == cat and r.get(name) is not None]
        if chosen:
            stacks.append(chosen)
            colors.append(color)
            labels.append("done" if cat == SUCCESS else cat)
    ax.hist(stacks, bins=edges, stacked=True, color=colors, label=labels, edgecolor="white", lw=0.4)
    ax.set_xlabel(_label(spec))
    ax.set_ylabel("runs")
    law = f"normal({spec.a:g}, {spec.b:g})" if spec.law == "normal" else f"uniform({spec.a:g}, {spec.b:g})"
    ax.set_title(f"{name} drawn from {law}", fontsize=9)
    ax.legend(fontsize=8)


def _counts(ax, rows, styles) -> None:
    counts = Counter(category(r) for r in rows)
    names = [c for c in styles if c in counts]
    ax.bar(range(len(names)), [counts[c] for c in names], color=[styles[c][0] for c in names])
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, fontsize=8)
    ax.set_ylabel("runs")
    ax.set_title("outcome of the noise repeats", fontsize=9)
