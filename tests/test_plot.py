# test_plot.py - ctl run --plot: columns per move, the contour drawn along its edge, predictions
import numpy as np
import pytest

pytest.importorskip("pymunk")
pytest.importorskip("matplotlib")

from pathlib import Path  # noqa: E402

from ctl_lang import compile_program  # noqa: E402
from ctl_lang.backends.pymunk_world import PymunkBackend  # noqa: E402
from ctl_lang.runtime import execute  # noqa: E402
from ctl_lang.runtime import plot as P  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def contour_run():
    path = ROOT / "programs" / "contour.ctl"
    plan = compile_program(path.read_text(encoding="utf-8"), str(path))
    return plan, execute(plan, PymunkBackend())


def test_the_contour_move_is_drawn_along_the_edge_and_the_approach_stays_readable(contour_run, tmp_path):
    plan, result = contour_run
    world = P._world(plan)
    tr = result.trace
    columns = P._columns(result, tr, tr["move"].astype(int), world)
    assert [c.along_edge for c in columns] == [False, True]  # approach against time
    assert columns[1].x[-1] == pytest.approx(1100.0, abs=15.0)  # `distance > 1100 mm` fired
    widths = P._widths(columns)
    assert widths[0] >= 0.12  # 29 of 5500 ticks, still an eighth of the width
    assert "24: y force > 9 N for 0.2 s" in columns[0].title.replace("\n", " ")
    out = P.plot_run(result, str(tmp_path / "c.png"), plan=plan)
    assert Path(out).read_bytes()[:4] == b"\x89PNG"


def test_the_predicted_error_is_the_plans_best(contour_run):
    plan, _ = contour_run
    y = plan.sequence[1].directions["y"]
    lo, hi, kind = P._best_prediction(y)
    pred = y.predictions
    assert kind == "arc" and lo == pytest.approx(pred["arc_force_error"])
    assert hi == max(v for k, v in pred.items() if k.startswith("arc_") and isinstance(v, float))
    assert P._best_prediction(plan.sequence[1].directions["x"]) == (None, None, "")


def test_noise_is_not_stretched_into_a_signal():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    P._floor_limits(ax, [np.full(100, 1e-7) + 1e-9 * np.arange(100)], P.FLOORS["angle"])
    lo, hi = ax.get_ylim()
    assert hi - lo >= P.FLOORS["angle"]
    spikes = np.zeros(1000)
    spikes[3] = 500.0  # a one-tick kick
    P._floor_limits(ax, [spikes + np.linspace(0, 10, 1000)], P.FLOORS["velocity"], clip=True)
    assert ax.get_ylim()[1] < 50.0
    plt.close(fig)
