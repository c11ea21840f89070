# bench_hostile_sizes.py - speed under hostile size: is each path linear? (issue 11)
"""Prints wall times, and the ratio of the time per item at the large size to the small size
(about 1 for a linear path; 10 would be quadratic at a 10x size), for:

* ``ctl check`` of a generated program of 10,000 and 100,000 lines (params that use earlier
  params, frames, tasks, and moves) — it was quadratic in the number of params (47k params
  took 16.7 s);
* a scripted ``ctl repl`` session of 500 and 5,000 entries (params, and a move every 500) —
  it was quadratic in entries (2,000 entries took 82 s);
* ``ctl check`` of a world file of 10,000 and 100,000 segments.

Not a test: figures vary with the machine and its load. Run:
``.venv/bin/python benchmarks/bench_hostile_sizes.py [--quick]`` (``--quick``: the small sizes
and a 30,000-line program only).
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HEAD = "world wall\nrobot { limit force 60 N }\nframe f {\n    origin at tool\n    orientation fixed to tool\n}\n"
MOVE = ("move compliantly in f {{ x: velocity {v}  y: force {f}  az: velocity 0 rad/s }} "
        "until time > 0.05 s\n")


def program(lines: int) -> str:
    """About ``lines`` lines: params (each of a few uses an earlier one), tasks with a move."""
    out = [HEAD]
    n = k = 0
    while n < lines - 10:
        out.append(f"param v{k} = {k % 9 + 1} mm/s\nparam f{k} = {k % 7 + 2} N\n"
                   f"param g{k} = f{k // 2} * 2\nparam w{k} = v{k} + 1 mm/s\n"
                   f"task t{k} {{\n    {MOVE.format(v=f'w{k}', f=f'g{k}').strip()}\n}}\n"
                   f"param h{k} = g{k} - 1 N\n")
        n += 9
        k += 1
    out.append(f"run t{k - 1}\n")
    return "".join(out)


def repl_script(entries: int) -> str:
    out = ["frame f {\n    origin at tool\n    orientation fixed to tool\n}\n"]
    for i in range(entries - 1):
        out.append(f"param p{i} = {i % 9 + 1} N\n" if i % 10 or i < 10 else f"param p{i} = p{i % 10} * 2\n")
        if i % 500 == 499:
            out.append(MOVE.format(v="0 mm/s", f="p0") + "\n")
    return "".join(out)


def world_file(segments: int) -> str:
    out = ['name = "long"\n']
    for i in range(segments):
        x = -1000.0 + 0.02 * i
        y0, y1 = (10.0 + 2.0 * math.sin(t / 7.0) for t in (x, x + 0.02))
        out.append(f"[[segment]]\na = [{x:.3f}, {y0:.4f}]\nb = [{x + 0.02:.3f}, {y1:.4f}]\n")
    return "".join(out)


def wall(argv: list[str], stdin: str | None = None, cwd: str | None = None) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ctl_lang", *argv], input=stdin, text=True, cwd=cwd,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    return time.perf_counter() - start


def compare(what: str, unit: str, one: str, sizes: tuple[int, int], run) -> None:
    """``run(n)`` -> (actual size, seconds) at the two sizes; prints both and the ratio."""
    (small, t_small), (large, t_large) = (run(n) for n in sizes)
    ratio = (t_large / large) / (t_small / small)
    print(f"{what}: {small:,} {unit} {t_small:.2f} s, {large:,} {unit} {t_large:.2f} s; "
          f"time per {one} at {large / small:.0f}x the size: {ratio:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    quick = ap.parse_args().quick
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)

        def check_program(n: int):
            path = folder / f"p{n}.ctl"
            text = program(n)
            path.write_text(text)
            return text.count("\n"), wall(["check", str(path)])

        def repl(n: int):
            return n, wall(["repl"], stdin=repl_script(n))

        def check_world(n: int):
            (folder / f"w{n}.toml").write_text(world_file(n))
            prog = folder / f"w{n}.ctl"
            prog.write_text(f'world "w{n}.toml"\n' + HEAD.split("\n", 1)[1] + MOVE.format(v="0 mm/s", f="5 N"))
            return n, wall(["check", str(prog)], cwd=str(folder))

        compare("ctl check, program", "lines", "line", (3_000, 30_000) if quick else (11_000, 111_000),
                check_program)
        compare("ctl repl, script", "entries", "entry", (250, 1_000) if quick else (500, 5_000), repl)
        compare("ctl check, world file", "segments", "segment",
                (1_000, 10_000) if quick else (10_000, 100_000), check_world)


if __name__ == "__main__":
    main()
