"""Cost of the compiler's one model (issue 12): what `ctl check` and `ctl compile` now pay for it.

Prints, in plain Python as the compiler runs them (no numpy):

- ``stability.analyse`` of the paper's laws (poles, gain margin, and the margin with one more
  tick of delay) and ``stability.step_metrics`` (rise, overshoot, settling from the simulated
  step), per call;
- ``predict.contour_errors`` for the contour world at 10 and 20 mm/s (the move simulated tick by
  tick over the whole edge), per call and per simulated tick;
- ``lower`` of ``programs/contour.ctl`` (everything above, as ``ctl check`` runs it), against the
  0.3 s a cold ``ctl check`` may take in all.

Not a test: figures vary with the machine and its load. Run:
``.venv/bin/python benchmarks/bench_one_model.py``.
"""

from __future__ import annotations

import pathlib
import time

from ctl_lang.check import check
from ctl_lang.compiler import lower, predict, stability
from ctl_lang.syntax import parse

ROOT = pathlib.Path(__file__).resolve().parent.parent
CHECK_BUDGET = 0.3  # s, a cold `ctl check` in all


def best_of(fn, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    model = stability.LoopModel(11.0, 0.75, 0.02, 0, 0.0056)
    for law, gains in (("PI", (1.0, 11.0)), ("PI", (0.75, 8.3)), ("I", (5.5,))):
        a = best_of(lambda: stability.analyse(law, gains, model))
        s = best_of(lambda: stability.step_metrics(law, gains, model))
        print(f"{law} {gains}: analyse {a * 1e3:.1f} ms, step_metrics {s * 1e3:.1f} ms")
    contour = predict.ContourModel(("PI", (0.75, 8.3)), 0.32, ("I", (1.0,)), 11.0, 0.75, 0.02, 0, 0.0056, 2.5)
    pieces = predict.contour_world_pieces(80.0)
    length = 200.0 + sum(p.length for p in pieces)  # lead-in straight aside
    for speed in (10.0, 20.0):
        t = best_of(lambda: predict.contour_errors(pieces, speed, 10.0, contour), repeat=3)
        ticks = (length / speed + 3.0) / 0.02
        print(f"contour model at {speed:g} mm/s: {t * 1e3:.1f} ms ({t / ticks * 1e6:.1f} us per tick, "
              f"{ticks:.0f} ticks)")
    path = ROOT / "programs" / "contour.ctl"
    text = path.read_text()
    checked = check(parse(text, str(path)), text, str(path))
    t = best_of(lambda: lower(checked), repeat=3)
    print(f"lower(programs/contour.ctl): {t * 1e3:.1f} ms = {t / CHECK_BUDGET:.0%} of a cold ctl check's "
          f"{CHECK_BUDGET:g} s")


if __name__ == "__main__":
    main()
