# test_world_physics.py - the pymunk planar world driven directly with hand-written twists
import math

import numpy as np
import pytest
from scipy import signal

from ctl_lang.backends import Backend, BackendError, BackendOptions, Twist, load_backend
from ctl_lang.backends.pymunk_world import PymunkBackend, loop_coefficients
from ctl_lang.backends.worlds import STYLUS_RADIUS
from ctl_lang.compiler.plan import RobotPlan, WorldPlan


def make(world="wall", params=None, seed=0, **robot) -> PymunkBackend:
    backend = PymunkBackend()
    backend.reset(BackendOptions(RobotPlan(**robot), WorldPlan(name=world, params=params or {}), seed=seed))
    return backend


def hold_force(backend, force, ticks, law="PI", record=None):
    """A 1-D force law along y in velocity form, normalised by the compliance (paper eq. 8, 11)."""
    c = 1.0 / backend.stiffness[1]
    T = backend.period
    wp = 11.0
    e_prev = 0.0
    out = []
    for _ in range(ticks):
        st = backend.read()
        e = force - st.wrench.fy
        if law == "PI":
            v = c * (wp * e + (e - e_prev) / T)
        else:  # I, kb = 0.5 wp
            v = c * 0.5 * wp * e
        e_prev = e
        backend.command(Twist(0.0, v, 0.0))
        backend.step()
        out.append(backend.read())
    return out


def t90(t, y, final):
    i = int(np.argmax(y >= 0.9 * final))
    return t[i - 1] + (0.9 * final - y[i - 1]) / (y[i] - y[i - 1]) * (t[i] - t[i - 1])


def test_entry_point_gives_a_backend():
    backend = load_backend("pymunk")
    assert isinstance(backend, PymunkBackend)
    assert isinstance(backend, Backend)
    assert backend.space == "planar"


def test_loop_coefficients_follow_a_ramp_with_the_lag_2_zeta_over_omega():
    P, V = loop_coefficients(11.0, 0.75, 30.0)  # long after the start: steady ramp following
    p = sum(a * b for a, b in zip(P, (0.0, 0.0, 0.0, 1.0)))
    assert p == pytest.approx(30.0 - 2 * 0.75 / 11.0, abs=1e-9)
    assert sum(a * b for a, b in zip(V, (0.0, 0.0, 0.0, 1.0))) == pytest.approx(1.0, abs=1e-9)


def test_position_step_has_the_second_order_rise_time():
    # the setpoint x_d + T*v steps at the start of the period (zero-order hold on the position):
    # one tick of v = step/T at 50 Hz is an exact position step at t = 0, followed through h(s)
    backend = make(rate=50.0, omega=11.0, zeta=0.75)
    T, step = backend.period, 10.0
    xs, ts, cmd = [0.0], [0.0], []
    for k in range(100):
        backend.command(Twist(step / T if k == 0 else 0.0, 0.0, 0.0))
        backend.step()
        st = backend.read()
        ts.append(st.t)
        xs.append(st.flange.x)
        cmd.append(st.commanded.x)
    ts, xs = np.array(ts), np.array(xs)
    assert cmd == pytest.approx([step] * 100, abs=1e-12)  # held from the first period on
    h = signal.TransferFunction([121.0], [1.0, 2 * 0.75 * 11.0, 121.0])
    _, y = signal.step(h, T=ts)
    assert np.max(np.abs(y * step - xs)) < 1e-6 * step  # the closed form: exact at the ticks
    fine = np.linspace(0.0, ts[-1], 20001)
    _, yf = signal.step(h, T=fine)
    assert t90(ts, xs, step) == pytest.approx(t90(fine, yf * step, step), rel=0.01)
    assert t90(fine, yf, 1.0) == pytest.approx(0.254, abs=1e-3)  # the paper's loop: 0.24 s (Fig. 9)
    overshoot = xs.max() / step - 1.0
    assert overshoot == pytest.approx(math.exp(-math.pi * 0.75 / math.sqrt(1 - 0.75 ** 2)), abs=0.003)
    assert backend.read().pose.x == pytest.approx(step, abs=0.01)  # the tool followed the flange


def test_free_space_tool_follows_the_commanded_twist():
    backend = make()
    twist = Twist(10.0, -5.0, 0.05)
    for _ in range(150):
        backend.command(twist)
        backend.step()
    before = backend.read().flange
    backend.command(twist)
    backend.step()
    st = backend.read()
    # the setpoint is a staircase, each step of v*T taken at the start of its period: it leads
    # the ramp v*t by half a period, so the steady lag of h(s) is 2*zeta/omega - T/2; the speed
    # is v on average over a period, with a small ripple at the period (0.2 % at the tick)
    lag = 2 * 0.75 / 11.0 - 0.5 * backend.period
    assert (st.flange.x - before.x) / backend.period == pytest.approx(10.0, rel=1e-6)
    assert (st.flange.y - before.y) / backend.period == pytest.approx(-5.0, rel=1e-6)
    assert st.twist.vx == pytest.approx(10.0, rel=5e-3)
    assert st.twist.vy == pytest.approx(-5.0, rel=5e-3)
    assert st.twist.wz == pytest.approx(0.05, rel=5e-3)
    assert st.commanded.x == pytest.approx(30.2, abs=1e-9)
    assert st.pose.x == pytest.approx(30.2 - 10.0 * lag, abs=0.01)
    assert st.pose.y == pytest.approx(-15.1 + 5.0 * lag, abs=0.01)
    assert abs(st.wrench.fx) < 0.05 and abs(st.wrench.fy) < 0.05  # free space: no force


def test_static_contact_force_is_stiffness_times_flange_past_the_wall():
    backend = make("wall", {"gap": 0.0})
    for k in range(120):  # 0.4 s at 5 mm/s, then hold still
        backend.command(Twist(0.0, 5.0 if k < 20 else 0.0, 0.0))
        backend.step()
    st = backend.read()
    wall_contact = backend.world.surface_y - STYLUS_RADIUS
    expected = backend.stiffness[1] * (st.flange.y - wall_contact)
    assert st.flange.y == pytest.approx(2.0, abs=1e-3)
    assert st.wrench.fy == pytest.approx(expected, rel=0.02)
    assert st.wrench.fy == pytest.approx(6.25, rel=0.02)  # 2 mm / 0.32 mm/N
    assert abs(st.wrench.fx) < 0.01
    assert st.pose.y == pytest.approx(wall_contact, abs=0.02)  # the wall holds the tool


def test_force_law_reaches_the_setpoint_against_the_wall():
    backend = make("wall", {"gap": 2.0})
    states = hold_force(backend, 10.0, 200)
    assert states[-1].wrench.fy == pytest.approx(10.0, abs=0.01)


def _press(backend, force, ticks):
    """The designed PI (kp 1, ki = wp) in the runtime's form: P term on the measured force."""
    c = 1.0 / backend.stiffness[1]
    T, wp = backend.period, 11.0
    F_prev, out = None, []
    for _ in range(ticks):
        F = backend.read().wrench.fy
        v = c * (wp * (force - F) - (F - (F if F_prev is None else F_prev)) / T)
        F_prev = F
        backend.command(Twist(0.0, v, 0.0))
        backend.step()
        out.append(backend.read())
    return out


@pytest.mark.parametrize("res", [0.05, 0.1, 0.2])
def test_resolution_makes_sustained_bounded_limit_cycles(res):
    k = 1 / 0.32
    # 10 N needs the flange 3.2 mm past the wall, which starts half a count away: the desired
    # position lies half-way between two (world-aligned) counts, gamma = 1/2 in eq. 21
    quantised = PymunkBackend(encoder_angle=0.0)
    quantised.reset(BackendOptions(RobotPlan(resolution=res), WorldPlan(name="wall", params={"gap": 0.5 * res})))
    forces = np.array([s.wrench.fy for s in _press(quantised, 10.0, 600)])
    late, later = forces[300:450], forces[450:]  # 6-9 s and 9-12 s: sustained, not decaying
    for part in (late, later):
        ptp = part.max() - part.min()
        assert 0.1 * k * res < ptp <= k * res  # a limit cycle, bounded by k0*dx (eq. 21)
    assert np.ptp(later) == pytest.approx(np.ptp(late), rel=0.5)
    assert later.mean() == pytest.approx(10.0, abs=k * res)
    exact = make("wall", {"gap": 0.5 * res})
    forces = np.array([s.wrench.fy for s in _press(exact, 10.0, 600)[300:]])
    assert forces.max() - forces.min() < 0.01 * k * res  # no resolution: no limit cycle


def _slide(servo_rate, vx, res=0.1, ticks=450):
    """Press 10 N on the wall while sliding along it at ``vx``; the force over the last 4 s."""
    backend = PymunkBackend(servo_rate=servo_rate)
    backend.reset(BackendOptions(RobotPlan(resolution=res), WorldPlan(name="wall", params={"gap": 0.5 * res})))
    c, T, wp = 1.0 / backend.stiffness[1], backend.period, 11.0
    F_prev, out = None, []
    for _ in range(ticks):
        F = backend.read().wrench.fy
        vy = c * (wp * (10.0 - F) - (F - (F if F_prev is None else F_prev)) / T)
        F_prev = F
        backend.command(Twist(vx, vy, 0.0))
        backend.step()
        out.append(backend.read().wrench.fy)
    return np.array(out[ticks - 200:])


def test_an_interpolating_servo_averages_the_counts_out_while_moving():
    # the joint servos at 1 kHz: static, the force limit-cycles; sliding along the wall at
    # 10 mm/s both (turned) encoder axes cross counts many times per period: no cycle left
    k = 1 / 0.32
    static, moving = np.ptp(_slide(1000.0, 0.0)), np.ptp(_slide(1000.0, 10.0))
    assert 0.1 * k * 0.1 < static <= k * 0.1
    assert moving < 0.25 * static
    # rounding only the 50 Hz setpoints (one servo tick per period) aliases: as large as static
    assert np.ptp(_slide(50.0, 10.0)) > 0.5 * static


def test_resolution_quantises_the_reported_pose_on_the_turned_encoder_axes():
    res = 0.1
    backend = make("wall", {"gap": 0.0}, resolution=res)
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)  # the default encoder angle, 30 deg
    for st in hold_force(backend, 10.0, 20, law="I"):
        a, b = c * st.pose.x + s * st.pose.y, c * st.pose.y - s * st.pose.x
        assert abs(a / res - round(a / res)) < 1e-9 and abs(b / res - round(b / res)) < 1e-9
    # the robot rests on the lattice of counts: once the force has settled (2-3 s), the servo
    # holds one encoder axis on a count while the other limit-cycles between two
    hold_force(backend, 10.0, 80, law="I")
    off = []
    for st in hold_force(backend, 10.0, 50, law="I"):
        a, b = c * st.flange.x + s * st.flange.y, c * st.flange.y - s * st.flange.x
        off.append((abs(a / res - round(a / res)), abs(b / res - round(b / res))))
    off = np.array(off)
    assert off.max(axis=0).min() < 0.02
    assert off.max(axis=0).max() > 0.1  # the other axis moves: not one lattice point for ever


def test_noise_is_reproducible_per_seed():
    def readings(seed):
        backend = make(noise=0.5, seed=seed)
        out = []
        for _ in range(300):
            backend.command(Twist(0.0, 0.0, 0.0))
            backend.step()
            out.append(backend.read().wrench)
        return np.array(out)

    a, b, c = readings(1), readings(1), readings(2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert a[:, 0].std() == pytest.approx(0.5, rel=0.15)
    assert a[:, 1].std() == pytest.approx(0.5, rel=0.15)
    assert abs(a[:, 1].mean()) < 0.1
    assert np.all(a[:, 2] == a[0, 2])  # the torque carries no noise


def test_moving_wall_moves_and_pushes_the_tool():
    toward = make("wall", {"gap": 2.0, "velocity": -5.0})
    for _ in range(50):  # hold still for 1 s: the wall comes 5 mm closer
        toward.command(Twist(0.0, 0.0, 0.0))
        toward.step()
    assert toward.workpiece_offset() == pytest.approx((0.0, -5.0), abs=1e-9)
    assert toward.read().wrench.fy == pytest.approx(toward.stiffness[1] * 3.0, rel=0.02)
    away = make("wall", {"gap": 0.0, "velocity": 4.0})
    for _ in range(25):
        away.command(Twist(0.0, 0.0, 0.0))
        away.step()
    assert away.workpiece_offset() == pytest.approx((0.0, 2.0), abs=1e-9)
    assert abs(away.read().wrench.fy) < 1e-6


def test_force_law_on_a_receding_wall_lags_by_v0_over_K_vx():
    backend = make("wall", {"gap": 1.0, "velocity": 1.0})
    states = hold_force(backend, 10.0, 500)  # PI with ki = wp: K_vx = c * wp
    error = 10.0 - np.mean([s.wrench.fy for s in states[-100:]])
    assert error == pytest.approx(1.0 / (0.32 * 11.0), rel=0.02)  # paper eq. (5)


def test_moving_contour_comes_at_the_tool():
    backend = make("contour", {"gap": 0.0, "velocity": -2.0})
    for _ in range(50):
        backend.command(Twist(0.0, 0.0, 0.0))
        backend.step()
    assert backend.workpiece_offset() == pytest.approx((0.0, -2.0))
    st = backend.read()
    assert st.wrench.fy == pytest.approx(2.0 / 0.32, rel=0.02)
    assert st.pose.y == pytest.approx(-2.0, abs=0.02)  # pushed back with the plate


def _follow_contour(friction=0.0, speed=10.0, force=10.0, until=690.0, fast=True):
    """A hand-written PI force law with velocity tracking along the contour (paper §4, Fig. 12).

    Returns per tick while following: arc length, the measured twist and the wrench in the task
    frame, and the tracking estimate theta = atan2(v_ty, v_tx).
    """
    backend = PymunkBackend(fast=fast)
    backend.reset(BackendOptions(RobotPlan(), WorldPlan(name="contour", params={"gap": 0.0, "friction": friction})))
    world, T, c = backend.world, backend.period, 1.0 / backend.stiffness[1]
    phi, e_prev, since, rows = 0.0, 0.0, None, []
    while True:
        st = backend.read()
        cp, sp = math.cos(phi), math.sin(phi)
        fx, fy = cp * st.wrench.fx + sp * st.wrench.fy, cp * st.wrench.fy - sp * st.wrench.fx
        tx, ty = cp * st.twist.vx + sp * st.twist.vy, cp * st.twist.vy - sp * st.twist.vx
        e = force - fy
        v_n = c * (8.3 * e + 0.75 * (e - e_prev) / T)
        e_prev = e
        v_t = w = 0.0
        if since is None and fy > 0.9 * force:
            since = st.t
        if since is not None and st.t - since >= 0.2:
            v_t = speed
            w = math.atan2(ty, tx) if tx * tx + ty * ty > 1.0 else 0.0
            s = world.arc_length((st.pose.x, st.pose.y))
            rows.append((s, tx, ty, fx, fy, math.atan2(ty, tx)))
            if s >= until:
                break
        backend.command(Twist(cp * v_t - sp * v_n, sp * v_t + cp * v_n, w))
        backend.step()
        phi += w * T
    out = np.array(rows)
    joins = np.array([p.s0 for p in world.pieces[1:]])
    away = np.min(np.abs(out[:, :1] - joins[None, :]), axis=1) > 40.0  # settled after a joint
    kinds = np.array([world.piece_at(v) for v in out[:, 0]])
    return {name: out[:, i] for i, name in enumerate(("s", "vx", "vy", "fx", "fy", "theta"))} | {
        "convex": (kinds == "convex") & away, "concave": (kinds == "concave") & away}


@pytest.fixture(scope="module")
def contour_follow():
    # past the last join (convex arc into the final straight, at 954 mm) and 40 mm of the straight
    return _follow_contour(until=1040.0)


def _chatter(run, kind, column):
    """Std of the tick-to-tick change of ``column`` over the ticks on ``kind`` arcs."""
    idx = np.flatnonzero(run[kind])
    idx = idx[1:][np.diff(idx) == 1]
    return float(np.std(run[column][idx] - run[column][idx - 1]))


def test_the_measured_velocity_is_as_smooth_on_the_concave_arc_as_on_the_convex_one(contour_follow):
    run = contour_follow
    assert run["concave"].sum() > 300 and run["convex"].sum() > 300
    # straight pieces of 1 degree chattered here: ~2 mm/s tick to tick, theta 6 mrad
    for column, bound in (("vx", 0.01), ("vy", 0.01), ("theta", 1e-4)):
        convex, concave = _chatter(run, "convex", column), _chatter(run, "concave", column)
        assert convex < bound and concave < bound, (column, convex, concave)
    # still pressing harder on the concave arc than on the convex one (paper eq. 25)
    assert np.mean(run["fy"][run["concave"]]) > 10.3 > 9.7 > np.mean(run["fy"][run["convex"]])


def test_friction_acts_on_the_concave_arc_as_on_the_convex_one(contour_follow):
    rough = _follow_contour(friction=0.1)
    for kind in ("convex", "concave"):
        smooth = contour_follow[kind] & (contour_follow["s"] < 690.0)  # the arcs the rough run saw
        # Coulomb: the tangential force grows by friction * normal force
        extra = np.mean(rough["fx"][rough[kind]]) - np.mean(contour_follow["fx"][smooth])
        assert extra == pytest.approx(0.1 * np.mean(rough["fy"][rough[kind]]), rel=0.05), kind


def test_the_measured_velocity_has_no_jolt_where_the_pieces_join(contour_follow):
    run = contour_follow
    s, v = run["s"], run["vx"]
    step = np.abs(np.diff(v))
    worst = []
    for j in [p.s0 for p in make("contour").world.pieces[1:]]:
        near = np.abs(s - j) < 20.0  # within 2 s at 10 mm/s
        before, after = v[(s > j - 20.0) & (s < j - 5.0)], v[(s > j + 5.0) & (s < j + 20.0)]
        # The tip speed itself steps at a join, by about 0.4 mm/s per piece: the flange lies
        # F/k = 3 mm deeper than the tip, so round an arc the tip (at R ± r from the centre)
        # runs (R + r)/(R + r - F/k) = 1.04 times as fast on a convex arc, 0.96 on a concave one.
        change = abs(np.mean(after) - np.mean(before))
        assert 0.3 < change < 0.9
        # That step is all: taken within a tick, with no dip or spike beyond the speeds on the two
        # pieces. A disc reached the stylus riding its neighbour 1.4 mm before the join, at a
        # kink of 1 degree (dips of 1.4 and 1.7 mm/s into the convex arcs), and past a join the
        # old and new contacts shared the load and held the tool back (0.2 and 0.5 mm/s).
        lo, hi = min(before.min(), after.min()), max(before.max(), after.max())
        assert lo - 0.1 < v[near].min() and v[near].max() < hi + 0.1, (j, lo, hi, v[near].min(), v[near].max())
        worst.append(float(np.max(step[near[1:]])))
        assert worst[-1] < change + 0.05, (j, change, worst[-1])
    # the stylus ran head on into the end cap of the final straight where it meets the last
    # disc: 10.4 -> 2.6 -> 28 mm/s in three ticks (a step of 14 mm/s); then 0.5, now 0.3
    assert worst[-1] < 0.35, worst
    assert max(worst) < 0.8, worst  # was 1.7 (at the concave arc's join with the last disc)


def test_a_disc_holds_a_tool_that_comes_at_its_arc_from_free_space():
    # the discs act only over their arcs, switched where the tool is: here 5 mm from the join
    backend = make("contour")
    (cx, cy), radius = backend.world.discs[0]
    for twist, ticks in ((Twist(50.0, 0.0, 0.0), 300), (Twist(0.0, cy / 2.0, 0.0), 100),
                         (Twist(0.0, 0.0, 0.0), 50), (Twist(-5.0, 0.0, 0.0), 250), (Twist(0.0, 0.0, 0.0), 50)):
        for _ in range(ticks):
            backend.command(twist)
            backend.step()
    st = backend.read()
    assert st.flange.x == pytest.approx(cx + radius + STYLUS_RADIUS - 7.5)  # 7.5 mm past the apex
    assert st.pose.x == pytest.approx(cx + radius + STYLUS_RADIUS, abs=0.02)  # held on the arc
    assert st.pose.y == pytest.approx(cy, abs=0.01)
    assert -st.wrench.fx == pytest.approx(backend.stiffness[0] * (st.pose.x - st.flange.x), rel=0.02)


def test_the_measured_velocity_is_steady_on_the_straight_parts(contour_follow):
    run = contour_follow
    # away from the joins and from the start of the slide (the position loop's step response:
    # 0 -> 10 mm/s in about 0.4 s, which alone made the straights look jittery, std 0.075 mm/s)
    for lo, hi in ((40.0, 160.0), (994.0, 1035.0)):
        idx = np.flatnonzero((run["s"] > lo) & (run["s"] < hi))
        assert len(idx) > 25
        assert np.max(np.abs(np.diff(run["vx"][idx]))) < 1e-3, (lo, hi)
        assert np.max(np.abs(np.diff(run["vy"][idx]))) < 1e-3, (lo, hi)


def test_actuation_disturbance_shifts_the_loop_by_force_over_servo_stiffness():
    backend = make("wall", {"gap": 0.0, "disturbance": 20.0, "disturbance_at": 1.0, "servo_stiffness": 50.0})
    for k in range(150):
        backend.command(Twist(0.0, 5.0 if k < 20 else 0.0, 0.0))
        backend.step()
        if k == 49:
            before = backend.read().wrench.fy
    after = backend.read().wrench.fy
    assert after - before == pytest.approx(backend.stiffness[1] * 20.0 / 50.0, rel=0.02)
    # closed force loop: no steady error for a step disturbance (paper eq. 19)
    backend = make("wall", {"gap": 1.0, "disturbance": 20.0, "disturbance_at": 2.0})
    states = hold_force(backend, 10.0, 250)
    peak = max(abs(s.wrench.fy - 10.0) for s in states[100:])
    assert 0.05 < peak < backend.stiffness[1] * 20.0 / 100.0
    assert states[-1].wrench.fy == pytest.approx(10.0, abs=0.01)


def _insert(backend, ticks, speed=5.0, lateral=True):
    c = backend.stiffness
    for _ in range(ticks):
        st = backend.read()
        fx, fy, mz = st.wrench
        ca, sa = math.cos(st.pose.az), math.sin(st.pose.az)
        # comply sideways and in rotation (force 0 in x and az of the tool), push along tool y
        vx = -8.3 * (ca * fx + sa * fy) / c[0] if lateral else 0.0
        w = -8.3 * mz / c[2] if lateral else 0.0
        backend.command(Twist(ca * vx - sa * speed, sa * vx + ca * speed, w))
        backend.step()
    return backend.read()


@pytest.mark.parametrize("offset", [0.0, 1.0])
def test_straight_peg_slides_into_the_hole(offset):
    backend = make("insertion", {"offset": offset}, compliance={"x": 0.2, "y": 0.2, "az": 1e-4})
    world = backend.world
    assert world.hole_width == pytest.approx(30.1)
    assert backend.insertion_depth() == pytest.approx(-world.mouth_y, abs=1e-9)  # above the hole
    _insert(backend, 400)  # 8 s at 5 mm/s: 5 mm to the mouth, then 35 mm in
    assert backend.insertion_depth() == pytest.approx(35.0 - 5 * 2 * 0.75 / 11.0, abs=0.2)
    st = _insert(backend, 150)  # on to the bottom and pressing it
    assert backend.insertion_depth() == pytest.approx(40.0, abs=0.05)
    assert st.wrench.fy > 5.0
    assert abs(backend.tool_pose().x) <= 0.05 + 1e-3  # inside the clearance


def test_passive_compliance_inserts_a_small_tilt_and_a_large_one_jams():
    # no comply law at all: the remote-centre compliance at the tip copes with 3 deg, not 6 deg
    def push(tilt):
        backend = make("insertion", {"tilt": math.radians(tilt), "offset": 1.0},
                       compliance={"x": 0.2, "y": 0.2, "az": 1e-4})
        st = _insert(backend, 500, lateral=False)
        return backend.insertion_depth(), st.wrench.fy

    depth, _ = push(3.0)
    assert depth > 39.9
    depth, fy = push(6.0)
    assert depth < 5.0 and fy > 100.0


def test_non_finite_twist_raises_a_backend_error():
    backend = make()
    for bad in (Twist(math.nan, 0.0, 0.0), Twist(0.0, math.inf, 0.0), Twist(0.0, 0.0, -math.inf)):
        with pytest.raises(BackendError, match="non-finite"):
            backend.command(bad)
    backend.step()  # the robot still runs with the last good command
    assert backend.read().t == pytest.approx(0.02)


def test_close_twice_is_safe_and_a_closed_backend_refuses_to_step():
    backend = make()
    backend.close()
    backend.close()
    with pytest.raises(BackendError):
        backend.step()
    with pytest.raises(BackendError):
        PymunkBackend().read()


def test_bad_robot_settings_are_backend_errors():
    with pytest.raises(BackendError, match="compliance"):
        make(compliance={"x": 0.0, "y": 0.32, "az": 1e-4})
    with pytest.raises(BackendError, match="position loop"):
        make(omega=0.0)


def test_substep_rate_is_an_option():
    backend = PymunkBackend()
    backend.reset(BackendOptions(RobotPlan(), WorldPlan(name="wall"), extra={"substep_rate": 1000.0}))
    assert backend.substeps == 20
    assert make().substeps == 40


def test_fast_and_public_pymunk_paths_agree():
    def run(fast):
        backend = PymunkBackend(fast=fast)
        backend.reset(BackendOptions(RobotPlan(), WorldPlan(name="wall", params={"gap": 1.0})))
        return [s.wrench.fy for s in hold_force(backend, 10.0, 60)]

    assert run(True) == pytest.approx(run(False), abs=1e-9)
    # and past a join on the contour, where the pieces are switched between substeps
    fast, public = _follow_contour(until=205.0), _follow_contour(until=205.0, fast=False)
    assert fast["vx"] == pytest.approx(public["vx"], abs=1e-9)
