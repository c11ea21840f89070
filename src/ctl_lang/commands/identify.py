# identify.py - `ctl identify TRACE`: the robot's position loop h(s) from a logged step
"""``ctl identify TRACE [--direction D] [--commanded COL --measured COL] [--time COL]
[--plot out.png] [--json]``.

Fits ``omega``, ``zeta`` and a dead time of the closed position loop to a logged position step
(:mod:`ctl_lang.identify`) and prints the fit, its quality and the ``robot { … }`` block to paste
into a program, so the compiler designs the force loops for the robot that was measured. Exit
codes: 0 fitted, 2 the trace cannot be identified from (no step, missing columns, unreadable).
"""

from __future__ import annotations

import os
import sys

__all__ = ["register", "handle", "format_fit"]

# Above this residual (share of the step) h(s) does not describe the measured response well.
POOR_FIT = 0.02


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "identify", help="fit the robot's position loop h(s) (omega, zeta, dead time) to a logged step",
        description="Fit the closed position loop h(s) = wp^2/(s^2 + 2 zeta wp s + wp^2) with a "
                    "dead time to a logged position step (a ctl_lang trace, CSV or MCAP, or any "
                    "CSV with a commanded and a measured position column) and print the robot "
                    "block to paste into a program. `ctl run programs/identify_step.ctl` logs "
                    "such a step on any backend.",
        epilog="exit codes: 0 fitted, 2 the trace has no usable step or cannot be read")
    p.add_argument("trace", help="the trace: .csv or .mcap")
    p.add_argument("--direction", metavar="D",
                   help="direction of a ctl_lang trace (default: the one whose setpoint moved most)")
    p.add_argument("--commanded", metavar="COL", help="commanded-position column of another CSV")
    p.add_argument("--measured", metavar="COL", help="measured-position column of another CSV")
    p.add_argument("--time", default="t", metavar="COL", help="time column in s (default t)")
    p.add_argument("--plot", metavar="OUT.png", help="draw measured, fitted and commanded positions")
    p.add_argument("--json", action="store_true", help="print the fit as JSON")
    p.set_defaults(handler=handle)


def handle(args) -> int:
    from ..errors import CtlError, Diagnostic
    from ..identify import IdentifyError, fit_step, load_step, robot_block
    from .common import output_path, print_json
    from .run import plot_file

    plot_path = output_path(plot_file(args.plot), "plot") if args.plot else None
    try:
        data = load_step(args.trace, args.direction, time=args.time, commanded=args.commanded,
                         measured=args.measured)
        fit = fit_step(data)
    except IdentifyError as exc:
        raise CtlError(Diagnostic(str(exc).removeprefix(f"{args.trace}: "), file=args.trace,
                                  hint="log a step with `ctl run programs/identify_step.ctl "
                                       "--trace step.csv`, or name the columns of another CSV "
                                       "with --commanded and --measured")) from None
    block = robot_block(fit)
    if plot_path:
        try:
            plot_fit(fit, plot_path)
        except Exception as exc:  # the numbers matter more than the picture
            print(f"warning: could not draw the plot: {exc}", file=sys.stderr)
            plot_path = None
    if args.json:
        print_json(_json(fit, block, plot_path))
    else:
        sys.stdout.write(format_fit(fit, block))
        if plot_path:
            print(f"plot: {plot_path}")
    return 0


def _json(fit, block: str, plot) -> dict:
    d = fit.data
    return {"trace": d.source, "direction": d.direction, "unit": d.unit, "samples": len(d.t),
            "step": fit.step, "step_time": fit.step_time,
            "omega": fit.omega, "omega_se": fit.omega_se, "zeta": fit.zeta, "zeta_se": fit.zeta_se,
            "dead_time": fit.dead_time, "dead_time_se": fit.dead_time_se, "offset": fit.offset,
            "rms": fit.rms, "rms_share": fit.rms_share, "r2": fit.r2,
            "poor_fit": fit.rms_share > POOR_FIT, "robot_block": block,
            "plot": os.path.abspath(plot) if plot else None}


def format_fit(fit, block: str) -> str:
    """The fit as ``ctl identify`` prints it: data, parameters with errors, quality, the block."""
    d = fit.data
    u = d.unit
    span = float(d.t[-1] - d.t[0])
    lines = [f"{d.source}: {d.direction}, a step of {fit.step:.4g} {u} at {fit.step_time:.3f} s, "
             f"{len(d.t)} samples over {span:.2f} s",
             f"  omega      {fit.omega:10.4g} rad/s   ± {fit.omega_se:.2g}",
             f"  zeta       {fit.zeta:10.4g}         ± {fit.zeta_se:.2g}",
             f"  dead time  {fit.dead_time * 1000:10.3g} ms      ± {fit.dead_time_se * 1000:.2g}",
             f"  fit        rms residual {fit.rms:.3g} {u} ({fit.rms_share:.2%} of the step), "
             f"R² {fit.r2:.6f}"]
    if fit.rms_share > POOR_FIT:
        lines.append(f"  warning: the residual is {fit.rms_share:.1%} of the step: h(s) with a dead "
                     f"time does not describe this response well (look at --plot)")
    lines.append("")
    lines.append("Paste into the program (the compiler then designs for this robot):")
    lines.append("")
    return "\n".join(lines) + "\n" + block


def plot_fit(fit, path: str) -> str:
    """Measured, fitted and commanded position around the step, and the residual below."""
    import matplotlib
    import numpy as np
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = fit.data
    t = d.t - fit.step_time
    fig, (ax, res) = plt.subplots(2, 1, figsize=(8, 6), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    # each commanded value drawn over the period it was applied (and held) for
    ax.step(t - d.applied_shift, d.commanded, where="post", color="#7f7f7f", lw=1,
            label="commanded (held)")
    ax.plot(t, d.measured, ".", color="#1f77b4", ms=4, label="measured")
    ax.plot(t, fit.fitted, "-", color="#d62728", lw=1.5,
            label=f"fitted h(s): ωp {fit.omega:.3g} rad/s, ζ {fit.zeta:.3g}, "
                  f"dead time {fit.dead_time * 1000:.2g} ms")
    ax.set_ylabel(f"{d.direction} position ({d.unit})")
    ax.set_title(f"{os.path.basename(d.source)}: step of {fit.step:.3g} {d.unit} — "
                 f"residual rms {fit.rms_share:.2%} of the step")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    residual = d.measured - fit.fitted
    res.plot(t, residual, color="#2ca02c", lw=1)
    res.axhline(0, color="black", lw=0.5)
    bound = max(float(np.max(np.abs(residual))) if len(residual) else 0.0, 1e-3 * abs(fit.step))
    res.set_ylim(-1.2 * bound, 1.2 * bound)  # never autoscale float noise into a "signal"
    res.set_ylabel(f"measured − fitted ({d.unit})")
    res.set_xlabel("time since the step (s)")
    res.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
