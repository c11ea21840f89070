# test_identify.py - `ctl identify`: h(s) recovered from logged steps, bad traces refused
import json
import re
from pathlib import Path

import numpy as np
import pytest

from ctl_lang.cli import main

ROOT = Path(__file__).resolve().parents[1]
STEP_PROGRAM = ROOT / "programs" / "identify_step.ctl"


def simulate_step(omega, zeta, dead_time, *, rate=50.0, step=10.0, t_step=0.3, t_end=2.5,
                  noise=0.0, resolution=0.0, seed=0):
    """A logged step made independently of ctl_lang's model: RK4 on the ODE of h(s) at 20 kHz,
    the input delayed and held, the output sampled at ``rate``, quantised and noisy."""
    h = 5e-5
    n = int(round(t_end / h))
    y = v = 0.0
    every = int(round(1.0 / (rate * h)))
    t_s, u_s, y_s = [], [], []

    def u(t):
        return step if t - dead_time >= t_step else 0.0

    for k in range(n + 1):
        t = k * h
        if k % every == 0:
            t_s.append(t)
            u_s.append(u(t + dead_time))  # logged when applied, before the dead time
            y_s.append(y)
        uk = u(t)  # constant over the substep (steps fall on substep boundaries)

        def f(y_, v_):
            return v_, omega * omega * (uk - y_) - 2.0 * zeta * omega * v_
        k1 = f(y, v)
        k2 = f(y + h / 2 * k1[0], v + h / 2 * k1[1])
        k3 = f(y + h / 2 * k2[0], v + h / 2 * k2[1])
        k4 = f(y + h * k3[0], v + h * k3[1])
        y += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    y_s = np.array(y_s)
    rng = np.random.default_rng(seed)
    if noise:
        y_s = y_s + rng.normal(0.0, noise, len(y_s))
    if resolution:
        y_s = np.round(y_s / resolution) * resolution
    return np.array(t_s), np.array(u_s), y_s


def write_csv(path, t, u, y):
    with open(path, "w", encoding="utf-8") as f:
        f.write("time_s,setpoint_mm,encoder_mm\n")
        for row in zip(t, u, y):
            f.write(",".join(f"{x:.9g}" for x in row) + "\n")


PAIRS = [(11.0, 0.75, 0.0, 50.0), (25.0, 0.5, 0.008, 250.0), (6.0, 1.2, 0.02, 50.0),
         (40.0, 0.35, 0.004, 250.0), (15.0, 0.9, 0.012, 100.0)]


@pytest.mark.parametrize("omega,zeta,dead,rate", PAIRS)
def test_identify_recovers_omega_and_zeta_within_3_percent(tmp_path, capsys, omega, zeta, dead, rate):
    t, u, y = simulate_step(omega, zeta, dead, rate=rate, noise=0.02, resolution=0.01,
                            seed=int(omega))
    trace = tmp_path / "step.csv"
    write_csv(trace, t, u, y)
    code = main(["identify", str(trace), "--time", "time_s", "--commanded", "setpoint_mm",
                 "--measured", "encoder_mm", "--json"])
    fit = json.loads(capsys.readouterr().out)
    assert code == 0
    assert fit["omega"] == pytest.approx(omega, rel=0.03)
    assert fit["zeta"] == pytest.approx(zeta, rel=0.03)
    assert fit["dead_time"] == pytest.approx(dead, abs=0.003)
    assert fit["step"] == pytest.approx(10.0) and not fit["poor_fit"]
    assert fit["rms"] == pytest.approx(0.02, rel=0.35)  # the residual is the noise we added


def _run_step_program(tmp_path, capsys, robot_lines, trace_name):
    source = STEP_PROGRAM.read_text(encoding="utf-8").replace(
        "    rate 1 / period\n", "    rate 1 / period\n" + robot_lines)
    prog = tmp_path / "step.ctl"
    prog.write_text(source, encoding="utf-8")
    trace = tmp_path / trace_name
    assert main(["run", str(prog), "--trace", str(trace)]) == 0
    capsys.readouterr()
    return trace


@pytest.mark.parametrize("omega,zeta", [(20.0, 0.5), (6.0, 1.2)])
def test_identify_a_step_logged_by_ctl_run_in_the_world(tmp_path, capsys, omega, zeta):
    """identify_step.ctl on the pymunk world, with a position resolution and sensor noise: the
    fit finds the world's h(s), and the 1 kHz servo's interpolation as about half a period."""
    pytest.importorskip("pymunk")
    robot = (f"    position_loop omega = {omega} rad/s, zeta = {zeta}\n"
             "    resolution 0.01 mm\n    noise 0.1 N\n")
    trace = _run_step_program(tmp_path, capsys, robot, "step.mcap")
    plot = tmp_path / "fit.png"
    assert main(["identify", str(trace), "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    got = re.search(r"position_loop omega = ([\d.]+) rad/s, zeta = ([\d.]+)", out)
    assert float(got.group(1)) == pytest.approx(omega, rel=0.03)
    assert float(got.group(2)) == pytest.approx(zeta, rel=0.03)
    assert out.startswith(f"{trace}: x, a step of 10 mm")
    assert plot.stat().st_size > 10_000
    # the servo's interpolation over the 20 ms period: a dead time of about half a period,
    # reported as a comment (the robot block's `delay` would add it to the commands again)
    dead = float(re.search(r"# and a dead time of ([\d.]+) ms \(0\.\d+ of the 20 ms period\)", out).group(1))
    assert 8.0 < dead < 11.0 and "    delay " not in out


def test_the_printed_robot_block_compiles_into_the_design(tmp_path, capsys):
    t, u, y = simulate_step(8.0, 0.6, 0.0, noise=0.01, seed=3)
    trace = tmp_path / "step.csv"
    write_csv(trace, t, u, y)
    assert main(["identify", str(trace), "--time", "time_s", "--commanded", "setpoint_mm",
                 "--measured", "encoder_mm"]) == 0
    out = capsys.readouterr().out
    block = out[out.index("robot {"):]
    prog = tmp_path / "designed.ctl"
    prog.write_text("world wall\n" + block + """
frame f { origin at tool  orientation fixed to tool }
move compliantly in f {
    x:  velocity 0 mm/s
    y:  force 10 N using PI
    az: velocity 0 rad/s
} until y force > 9 N for 0.2 s
""", encoding="utf-8")
    assert main(["compile", str(prog), "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["robot"]["omega"] == pytest.approx(8.0, rel=0.03)
    law = plan["tasks"]["main"]["moves"][0]["directions"]["y"]["law"]
    assert law["ki"] == pytest.approx(plan["robot"]["omega"])  # PI designed with ki = wp (eq. 13)


def _refused(capsys, *argv):
    code = main(["identify", *argv])
    err = capsys.readouterr().err
    assert code == 2
    return err


def test_a_trace_with_no_step_is_refused(tmp_path, capsys):
    t = np.arange(0.0, 2.0, 0.02)
    trace = tmp_path / "flat.csv"
    write_csv(trace, t, np.full_like(t, 3.0), 3.0 + 0.01 * np.sin(t))
    err = _refused(capsys, str(trace), "--time", "time_s", "--commanded", "setpoint_mm",
                   "--measured", "encoder_mm")
    assert f"{trace}: no step in the commanded position `encoder_mm`" in err
    assert "identify_step.ctl" in err and "Traceback" not in err


def test_a_ramp_is_not_a_step(tmp_path, capsys):
    t = np.arange(0.0, 2.0, 0.02)
    trace = tmp_path / "ramp.csv"
    write_csv(trace, t, 5.0 * t, 5.0 * t - 0.5)
    err = _refused(capsys, str(trace), "--time", "time_s", "--commanded", "setpoint_mm",
                   "--measured", "encoder_mm")
    assert "a ramp or noise, not a step" in err


def test_missing_columns_and_unreadable_files_say_what_is_wrong(tmp_path, capsys):
    trace = tmp_path / "other.csv"
    write_csv(trace, [0.0, 1.0], [0.0, 1.0], [0.0, 1.0])
    err = _refused(capsys, str(trace))
    assert "no time column `t`" in err
    err = _refused(capsys, str(trace), "--time", "time_s")
    assert "no commanded position (cmd_x, …)" in err and "--commanded and --measured" in err
    err = _refused(capsys, str(trace), "--time", "time_s", "--commanded", "nope", "--measured",
                   "encoder_mm")
    assert "no column `nope`" in err
    err = _refused(capsys, str(tmp_path / "missing.csv"))
    assert "cannot read the file" in err
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x00\x01 not mcap")
    assert "not a readable MCAP trace" in _refused(capsys, str(junk))


def test_identify_is_registered_and_light():
    """`ctl identify` is a command; importing its module pulls in neither scipy nor matplotlib."""
    import subprocess
    import sys
    code = ("import sys, ctl_lang.cli as c; c.build_parser(); "
            "print(sorted(m for m in ('scipy', 'matplotlib', 'pymunk', 'mcap') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_a_step_up_and_back_down_is_fitted_whole(tmp_path, capsys):
    t, up, y_up = simulate_step(14.0, 0.6, 0.006, noise=0.01, seed=5)
    _, down, y_down = simulate_step(14.0, 0.6, 0.006, t_step=1.4)  # the same step 1.1 s later
    trace = tmp_path / "updown.csv"
    write_csv(trace, t, up - down, y_up - y_down)
    assert main(["identify", str(trace), "--time", "time_s", "--commanded", "setpoint_mm",
                 "--measured", "encoder_mm", "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert fit["step"] == pytest.approx(10.0) and fit["step_time"] == pytest.approx(0.3, abs=0.021)
    assert fit["omega"] == pytest.approx(14.0, rel=0.03) and fit["zeta"] == pytest.approx(0.6, rel=0.03)
