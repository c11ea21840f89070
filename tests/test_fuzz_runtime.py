# test_fuzz_runtime.py - fuzzed programs through the front end, and the accepted ones run in the world
"""The runtime fuzzer of issue 11.

A seeded generator writes plausible but hostile programs: every world, robot settings inside
and outside their ranges, setpoints from zero to absurd, ramps, laws with odd gains, tracked and
world-fixed frames, and `until` lines that divide by measurements, compare with tiny or huge
values and hold for odd durations. Each program goes through parse → check → lower in this
process (a CtlError is fine, anything else fails the test); the accepted ones are then run in
the pymunk world by a worker **subprocess**, so that a crash of the physics engine (the SIGABRT
a compliance of 1e-320 mm/N used to cause) or an exception the CLI would call internal shows
here as a failure instead of killing pytest. Every run must end done, fail or stopped.

Derandomized: the seed is fixed (``CTL_FUZZ_SEED`` picks another when exploring locally).
"""

from __future__ import annotations

import json
import os
import random
import subprocess
import sys
import textwrap

from ctl_lang.check import check
from ctl_lang.compiler import lower
from ctl_lang.errors import CtlError
from ctl_lang.syntax import parse

SEED = int(os.environ.get("CTL_FUZZ_SEED", "20261215"))
CANDIDATES = 1500  # programs generated (all through the front end)
MAX_RUNS = 400  # accepted programs run in the world

FORCES = ["0 N", "0.001 N", "1 N", "5 N", "10 N", "-10 N", "60 N", "500 N", "1e5 N", "1e6 N", "2e6 N", "1e-9 N"]
SPEEDS = ["0 mm/s", "1 mm/s", "10 mm/s", "-20 mm/s", "300 mm/s", "5000 mm/s", "1e5 mm/s", "2e5 mm/s",
          "1e-12 mm/s"]
SPINS = ["0 rad/s", "0.1 rad/s", "-1 rad/s", "10 deg/s", "500 rad/s", "2000 rad/s"]
TORQUES = ["0 N*mm", "10 N*mm", "-100 N*mm", "1e8 N*mm"]
TIMES = ["0 s", "0.01 s", "0.05 s", "0.1 s", "0.2 s", "1e-9 s", "-1 s"]
SMALL = ["0", "1e-300", "1e-9", "0.5", "1", "3", "1e9", "1e300"]


def _pick(rng: random.Random, items):
    return items[rng.randrange(len(items))]


def _world(rng):
    kind = rng.randrange(4)
    if kind == 0:
        return "world wall"
    if kind == 1:
        return (f"world wall {{ gap = {_pick(rng, ['0 mm', '2 mm', '10 mm', '-1 mm', '1e7 mm'])}, "
                f"velocity = {_pick(rng, ['0 mm/s', '5 mm/s', '-5 mm/s', '1e4 mm/s'])}, "
                f"friction = {_pick(rng, ['0', '0.3', '2', '-0.1'])} }}")
    if kind == 2:
        return f"world contour {{ gap = {_pick(rng, ['0 mm', '3 mm', '1e6 mm'])} }}"
    return (f"world insertion {{ tilt = {_pick(rng, ['0 deg', '2 deg', '-45 deg', '1e4 deg'])}, "
            f"offset = {_pick(rng, ['0 mm', '1 mm', '-3 mm', '1e3 mm'])} }}")


def _robot(rng):
    items = []
    if rng.random() < 0.4:
        items.append(f"position_loop omega = {_pick(rng, ['11 rad/s', '0.01 rad/s', '1000 rad/s', '1e5 rad/s'])}, "
                     f"zeta = {_pick(rng, ['0.75', '0.01', '100', '1e-9'])}")
    if rng.random() < 0.5:
        items.append(f"compliance {_pick(rng, ['0.32 mm/N', '1e-6 mm/N', '100 mm/N', '1e-320 mm/N', '3 N/mm'])}")
    if rng.random() < 0.4:
        items.append(f"rate {_pick(rng, ['50 Hz', '1 Hz', '0.1 Hz', '1 kHz', '10 kHz', '1e5 Hz'])}")
    if rng.random() < 0.3:
        items.append(f"noise {_pick(rng, ['0 N', '0.5 N', '1e4 N'])}")
    if rng.random() < 0.3:
        items.append(f"resolution {_pick(rng, ['0 mm', '0.01 mm', '100 mm'])}")
    for kind, values in (("force", ["60 N", "1e-3 N", "1e6 N"]), ("velocity", ["500 mm/s", "1e-3 mm/s"]),
                         ("torque", ["1e4 N*mm", "1e9 N*mm"])):
        if rng.random() < 0.3:
            items.append(f"limit {kind} {_pick(rng, values)}")
    return "robot {\n    " + "\n    ".join(items) + "\n}" if items else ""


def _frame(rng):
    origin = _pick(rng, ["origin at tool", "origin at tool",
                         f"origin at world ({_pick(rng, ['0 mm', '10 mm', '1e6 mm'])}, 0 mm)"])
    orientation = _pick(rng, ["orientation fixed to tool", "orientation tracked",
                              f"orientation fixed to world {_pick(rng, ['0 deg', '30 deg', '-1e3 deg'])}"])
    return f"frame f {{\n    {origin}\n    {orientation}\n}}"


def _setpoint(rng, values):
    if rng.random() < 0.2:
        return f"ramp({_pick(rng, values)}, {_pick(rng, values)}, {_pick(rng, TIMES)})"
    if rng.random() < 0.15:
        return f"{_pick(rng, values)} * {_pick(rng, SMALL)}"
    if rng.random() < 0.1:
        return f"{_pick(rng, values)} / {_pick(rng, SMALL)}"
    return _pick(rng, values)


def _law(rng):
    roll = rng.random()
    if roll < 0.5:
        return ""
    if roll < 0.7:
        return f" using {_pick(rng, ['PI', 'I', 'state_feedback'])}"
    if roll < 0.85:
        return f" using PI(kp = {_pick(rng, ['0.75', '1e-6', '1e3', '1e300'])}, ki = {_pick(rng, ['8 /s', '1e-9 /s', '1e4 /s'])})"
    return f" using PI(speed = {_pick(rng, ['50 %', '100 %', '1 %', '0 %'])})"


def _directions(rng):
    lines = []
    for d in ("x", "y"):
        if rng.random() < 0.5:
            lines.append(f"{d}: velocity {_setpoint(rng, SPEEDS)}")
        else:
            lines.append(f"{d}: force {_setpoint(rng, FORCES)}{_law(rng)}")
    roll = rng.random()
    if roll < 0.5:
        lines.append(f"az: velocity {_setpoint(rng, SPINS)}")
    elif roll < 0.8:
        lines.append(f"az: force {_pick(rng, TORQUES)}{_law(rng)}")
    else:
        lines.append(f"az: track on {_pick(rng, ['velocity', 'force'])}")
    return lines


def _until(rng):
    lines = []
    for _ in range(rng.randrange(3)):
        cond = _pick(rng, [
            f"y force > {_pick(rng, FORCES)}", f"x force / y force > {_pick(rng, SMALL)}",
            f"y position / time > {_pick(rng, SPEEDS)}", f"distance > {_pick(rng, ['0 mm', '1 mm', '1e9 mm'])}",
            f"abs(x velocity) < {_pick(rng, SPEEDS)}", f"not (y force < {_pick(rng, FORCES)})",
            f"az position > {_pick(rng, ['0 deg', '90 deg', '1e3 deg'])}",
            f"y force * y force > {_pick(rng, FORCES)} * 1 N",
            f"sin(az displacement) > {_pick(rng, SMALL)}",
        ])
        held = f" for {_pick(rng, TIMES)}" if rng.random() < 0.3 else ""
        outcome = _pick(rng, ["next", "done", 'fail "fuzz"'])
        lines.append(f"{cond}{held} => {outcome}")
    lines.append(f"time > {_pick(rng, ['0 s', '0.05 s', '0.2 s', '0.3 s'])} => done")
    return "until {\n    " + "\n    ".join(lines) + "\n}"


def program(rng: random.Random) -> str:
    move = ("move compliantly in f {\n    " + "\n    ".join(_directions(rng)) + "\n} " + _until(rng))
    parts = [_world(rng), _robot(rng), _frame(rng)]
    if rng.random() < 0.3:
        parts += [f"task t(v = {_pick(rng, SPEEDS)}) {{\n{move}\n}}", "run t"]
    else:
        parts.append(move)
    return "\n".join(p for p in parts if p) + "\n"


_WORKER = textwrap.dedent("""
    import json, sys, traceback
    from ctl_lang.commands.run import run_file
    from ctl_lang.errors import CtlError
    out = []
    for path in json.load(open(sys.argv[1])):
        try:
            result, _ = run_file(path, max_time=1.0, seed=1)
            out.append(result.outcome)
        except CtlError as exc:
            out.append("error: " + exc.diagnostics[0].message)
        except BaseException as exc:  # what the CLI would call an internal error
            out.append("INTERNAL " + path + ": " + "".join(traceback.format_exception_only(exc)).strip())
    json.dump(out, open(sys.argv[2], "w"))
""")


def test_fuzzed_programs_are_rejected_cleanly_or_run_to_a_clean_end(tmp_path):
    rng = random.Random(SEED)
    accepted: list[str] = []
    rejected = 0
    for k in range(CANDIDATES):
        text = program(rng)
        try:
            lower(check(parse(text, "fuzz.ctl"), text, "fuzz.ctl"))
        except CtlError as exc:
            assert exc.render(text)
            rejected += 1
            continue
        if len(accepted) < MAX_RUNS:
            path = tmp_path / f"p{k:04d}.ctl"
            path.write_text(text)
            accepted.append(str(path))
    assert rejected > CANDIDATES // 10 and len(accepted) > 100  # both sides are exercised

    listing, results = tmp_path / "programs.json", tmp_path / "results.json"
    listing.write_text(json.dumps(accepted))
    worker = subprocess.run([sys.executable, "-c", _WORKER, str(listing), str(results)], cwd=tmp_path,
                            capture_output=True, text=True, timeout=900)
    assert worker.returncode == 0, f"worker died (signal {-worker.returncode})" if worker.returncode < 0 \
        else worker.stderr[-3000:]
    outcomes = json.loads(results.read_text())
    internal = [o for o in outcomes if o.startswith("INTERNAL")]
    assert not internal, internal[:5]
    assert len(outcomes) == len(accepted)
    ends = {o for o in outcomes if not o.startswith("error:")}
    assert ends <= {"done", "fail", "stopped"} and {"done", "stopped"} <= ends
