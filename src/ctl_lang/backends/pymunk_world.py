# pymunk_world.py - the default backend: a planar robot with a compliant tool in a pymunk world
"""The pymunk planar world (DESIGN.md §6; the robot model of the paper's §2, Fig. 3).

What happens in one control period ``T = 1/rate`` (after ``command(twist)``, in ``step()``):

1. **Position setpoint.** The commanded tool twist (world frame) is integrated into the position
   setpoint once per period, ``x_d,k+1 = x_d,k + T·v_k`` (x, y, az), and the new setpoint is
   applied as a **step** at the start of the period and held over it (a zero-order hold on the
   position: the paper's controller sends position setpoints to the joint controllers every
   period; the command acts in the tick it was computed, no dead time). This is the timing the
   compiler's stability model assumes (``compiler/stability.py``).
2. **Position loop.** The robot flange follows ``x_d`` per direction through the identified closed
   position loop ``h(s) = wp² / (s² + 2 zeta wp s + wp²)`` (paper eq. 6), simulated at the physics
   substep rate (2 kHz by default). Without a position resolution the loop is integrated exactly
   (closed form for the held input), as a few precomputed coefficient rows applied once per
   period. With a resolution ``Δx`` the joint controllers work in encoder counts, as a real
   robot's do. They run at their own rate (``servo_rate``, 1 kHz by default) and interpolate, as
   industrial controllers do: over each control period the servo setpoint moves linearly from the
   last 50 Hz setpoint to the new one (arriving at the period's end, so on average half a period
   later than the held step of the exact path), and each servo tick rounds it to a count,
   ``Q(x_d)``, and holds that count. The robot can only rest on the lattice of counts, so a
   static contact can only take the forces ``k0·(count − wall)``: when ``F_d`` lies between two of them, the external
   loop's integrator drifts ``x_d`` until the next count, the robot moves towards it, the force
   passes ``F_d`` and the integrator drifts back — the static force limit cycle of the paper's
   §3.6, bounded by ``k0·Δx`` (eq. 21: the robot turns back before it completes the count).
   The encoders measure along axes turned by ``encoder_angle`` (30° by default) from the world
   axes, standing for the joint axes of a real arm: whenever the tool moves in the plane, both
   encoder axes move, the interpolated setpoint crosses counts many times per control period and
   the rounding error averages out in the position loop instead of locking into a cycle (the
   paper's dynamic case, Fig. 12; ``ctl reproduce`` claim 8b: 0.001–0.005 N of ripple on the
   contour's straight parts at 10 mm/s with 0.1 mm, against a 0.07 N static cycle). Rounding only
   the 50 Hz setpoints (``servo_rate`` = the control rate, or 0) aliases instead: a slow ripple of
   0.02–0.05 N, as large as the static cycle. Contact forces do not disturb the loop (the paper
   assumes they are compensated); an actuation disturbance force ``F`` (world parameters ``disturbance``,
   ``disturbance_at``) enters as a position offset ``F / k_pp`` (``servo_stiffness``, default
   100 N/mm) along the tool's start +y, as in eq. (19).
3. **Passive compliance and force sensor.** The flange is a kinematic pymunk body moved along the
   loop's trajectory (its velocity is set each substep so that it arrives). A spring-damper joins
   it to a dynamic tool body: stiffness ``k = 1/compliance`` per direction (x, y in the flange
   axes, and az), damping ``c = k·τ`` with the robot's ``damping`` τ (5.6 ms by default: 0.7 of
   critical with the default tool), tool mass and inertia chosen so that the tool's resonance
   (250 rad/s by default) lies far above ``wp``. The spring acts at the tool tip (the
   compliance centre: the stylus centre, the peg's tip centre), so the tool turns about its tip.
   The force sensor reads the spring-damper wrench: the force the tool exerts on the environment,
   in world axes (+y when the tool presses a workpiece lying at +y); torque about the tool tip.
   Curved workpiece edges collide exactly with a round tool: a convex arc is a static disc, a
   concave arc (a world's ``hollows``) a one-sided slide joint keeping the tool tip inside its
   circle (see ``_hollow``); straight pieces would kink the tool's path at every joint. A
   straight that ends tangent to a disc has no end cap there (see ``_open_end``): the disc
   stands for it. For a round tool each disc (given its ``disc_sweeps``) and each hollow acts
   only over its own arc, switched exactly where the pieces join (see ``_switch_pieces``), so
   the tool passes from one piece to the next at the overlap it is kept at, tangentially.
4. **Measurement.** ``read()`` reports the tool tip pose (quantised by the resolution on the
   encoder axes), the tool
   twist (not quantised: a tachometer), the wrench plus Gaussian sensor noise (``noise`` std on
   fx and fy; the torque has no noise), the setpoint ``x_d`` as ``commanded`` and the flange pose.

A moving workpiece (world parameter ``velocity``, along the tool's start +y, away from the tool
when positive) is simulated exactly in its own frame; ``workpiece_offset()`` says how far it went.

Units inside: mm, N, s, rad, so mass is in N·s²/mm (= 1000 kg) and inertia in N·mm·s².
Options (constructor keywords, or ``BackendOptions.extra`` with the same names):
``substep_rate`` (Hz, 2000), ``tool_frequency`` (rad/s, 250), ``tool_damping`` (0.7 of critical, used
only for a robot plan without ``damping``),
``encoder_angle`` (rad, π/6: the encoder axes' angle to the world axes when a resolution is set),
``servo_rate`` (Hz, 1000: the joint servos' rate with a resolution; 0 rounds the control-rate
setpoints, held over the period, as the exact path holds them).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
import pymunk

from ..compiler.plan import RobotPlan, WorldPlan
from .base import BackendError, BackendOptions, Pose, State, Twist, Wrench
from .worlds import World, build_world

__all__ = ["PymunkBackend", "loop_coefficients"]

# The compliance springs are long springs anchored far away on the flange so that each acts along
# one flange axis only: its sideways stiffness is tension/length, negligible at this length.
_SPRING_ARM = 1.0e6  # mm
# Contacts: overlap beyond the world's contact_slop is removed with a time constant of 5 ms
# (pymunk's default is tuned for 60 Hz games in pixels).
_BIAS = math.exp(-200.0)
# Switching the pieces of a curved edge where they join (see _switch_pieces): both neighbours act
# over this much travel about the join (mm along the edge), and a hollow's joint holds the tool
# this far inside the overlap it keeps (mm), so that it already holds when it is switched on.
_HANDOVER = 1.0e-3
_HOLD = 1.0e-5
_OFF = pymunk.ShapeFilter(categories=0)  # a disc that collides with nothing
_ON = pymunk.ShapeFilter()


def _expm2(m: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
    """exp of the 2x2 matrix ((a, b), (c, d)) by scaling and squaring with a Taylor series."""
    a, b, c, d = m
    norm = max(abs(a) + abs(b), abs(c) + abs(d))
    k = max(0, math.ceil(math.log2(norm / 0.25))) if norm > 0.25 else 0
    s = 2.0 ** -k
    a, b, c, d = a * s, b * s, c * s, d * s
    ra, rb, rc, rd = 1.0, 0.0, 0.0, 1.0  # result
    ta, tb, tc, td = 1.0, 0.0, 0.0, 1.0  # term
    for n in range(1, 20):
        ta, tb, tc, td = (ta * a + tb * c) / n, (ta * b + tb * d) / n, (tc * a + td * c) / n, (tc * b + td * d) / n
        ra, rb, rc, rd = ra + ta, rb + tb, rc + tc, rd + td
    for _ in range(k):
        ra, rb, rc, rd = ra * ra + rb * rc, ra * rb + rb * rd, rc * ra + rd * rc, rc * rb + rd * rd
    return ra, rb, rc, rd


def loop_coefficients(omega: float, zeta: float, tau: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Exact response of h(s) after ``tau`` to a ramp input ``u0 + r·t``, from state ``(p0, v0)``.

    Returns the rows ``P`` and ``V`` with ``p(tau) = P·(p0, v0, u0, r)`` and
    ``v(tau) = V·(p0, v0, u0, r)``. The loop ``p'' + 2 zeta w p' + w² p = w² u`` (paper eq. 6)
    follows a ramp with the lag ``2 zeta r / w``; the rest decays by the matrix exponential.
    """
    w, z = omega, zeta
    f11, f12, f21, f22 = _expm2((0.0, tau, -w * w * tau, -2.0 * z * w * tau))
    lag = 2.0 * z / w
    P = (f11, f12, 1.0 - f11, tau - lag + lag * f11 - f12)
    V = (f21, f22, -f21, 1.0 + lag * f21 - f22)
    return P, V


def _fast_api():
    """pymunk's C functions, for the inner substep loop (a third of the cost of the wrappers).

    ``Space.step`` only adds, around ``cpSpaceStep``, the handling of callbacks and of shapes
    added or removed during a step; this backend uses neither, so calling the C function directly
    is the same step. Falls back to the public API if the private module ever changes.
    """
    try:
        from pymunk._chipmunk_cffi import lib
        return lib.cpSpaceStep, lib.cpBodySetVelocity, lib.cpBodySetAngularVelocity
    except (ImportError, AttributeError):  # pragma: no cover - depends on the pymunk version
        return None


class PymunkBackend:
    """The planar world backend (``--backend pymunk``, the default); see the module docstring."""

    space = "planar"

    def __init__(self, substep_rate: float = 2000.0, tool_frequency: float = 250.0,
                 tool_damping: float = 0.7, fast: bool = True, encoder_angle: float = math.pi / 6,
                 servo_rate: float = 1000.0):
        self.period = 1.0 / 50.0
        self._defaults = {"substep_rate": substep_rate, "tool_frequency": tool_frequency,
                          "tool_damping": tool_damping, "fast": fast, "encoder_angle": encoder_angle,
                          "servo_rate": servo_rate}
        self._space: Optional[pymunk.Space] = None
        self._closed = False
        self.world: Optional[World] = None

    # ---- protocol ----------------------------------------------------------------------------

    def reset(self, options: BackendOptions) -> None:
        """Build the world in its start state from the program's robot and world plans."""
        robot: RobotPlan = options.robot if options.robot is not None else RobotPlan()
        plan: WorldPlan = options.world if options.world is not None else WorldPlan(name="wall")
        opts = {**self._defaults, **{k: v for k, v in (options.extra or {}).items() if k in self._defaults}}
        self._configure_robot(robot, opts)
        self.world = build_world(plan, options.base_dir)
        self._build_space(self.world, opts)
        self._rng = np.random.default_rng(options.seed)
        self._noise: list[float] = []
        self._noise_at = 0
        self._closed = False
        self._state = self._measure()

    def read(self) -> State:
        """The state at the end of the last period (the same object until the next ``step``)."""
        if self._space is None:
            raise BackendError("the pymunk world is not running: call reset() first")
        return self._state

    def command(self, twist: Twist) -> None:
        """The tool twist (world frame: mm/s, mm/s, rad/s) to hold over the coming period."""
        vx, vy, wz = twist
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(wz)):
            raise BackendError(f"non-finite commanded twist ({vx}, {vy}, {wz}); the robot was not moved")
        self._twist = (float(vx), float(vy), float(wz))

    def step(self) -> None:
        """Advance one control period: setpoint step, position loop, physics substeps, sensor."""
        if self._space is None:
            raise BackendError("the pymunk world is not running: call reset() first")
        T = self.period
        r = self._twist
        prev = self._xd
        xd = self._xd = (self._xd[0] + r[0] * T, self._xd[1] + r[1] * T, self._xd[2] + r[2] * T)
        u0 = list(xd)  # the setpoint held over this period
        if self._dist_offset and self._tick * T >= self._dist_at - 1e-9:
            # actuation disturbance: the loop settles at x_d + F/k_pp (paper eq. 19)
            u0[0] += self._dist_offset[0]
            u0[1] += self._dist_offset[1]
        fb, sp = self._flange, self._space
        fine = self._pieces and self._switch_period()
        p, v = self._p, self._v
        ox, oy = self._offset(self._tick)
        # re-anchor: no drift between the loop and the kinematic body (in the workpiece's frame)
        fb.position = (p[0] - ox, p[1] - oy)
        fb.angle = p[2]
        if self._resolution > 0 and self._servo_ticks:
            rows = self._servo_period(p, v, prev, xd, u0[0] - xd[0], u0[1] - xd[1])
        elif self._resolution > 0:
            # the joint controllers take the setpoint in encoder counts (see the module docstring)
            qx, qy = self._quantise(xd[0], xd[1])
            u0[0] += qx - xd[0]
            u0[1] += qy - xd[1]
            rows = (self._coef @ np.array((p, v, u0, self._minus_wp_vel))).tolist()
        else:
            rows = (self._coef @ np.array((p, v, u0, self._minus_wp_vel))).tolist()
        if self._step_fn is not None and not self._first:
            step, setv, setw = self._step_fn
            space, body, dt = sp._space, fb._body, self._dt
            if fine:  # a join is near: switch the pieces at the substep where the tool passes it
                switch = self._switch_ahead
                for row in rows[:-2]:
                    setv(body, (row[0], row[1]))
                    setw(body, row[2])
                    switch()
                    step(space, dt)
            else:
                for row in rows[:-2]:
                    setv(body, (row[0], row[1]))
                    setw(body, row[2])
                    step(space, dt)
        else:
            for row in rows[:-2]:
                fb.velocity = (row[0], row[1])
                fb.angular_velocity = row[2]
                if fine:
                    self._switch_ahead()
                sp.step(self._dt)
            self._first = False
        self._p, self._v = rows[-2], rows[-1]
        if self._settle_target:
            vx, vy = self._tool.velocity
            if vx * vx + vy * vy > 1.0:  # sliding (faster than 1 mm/s)
                self._tool.each_arbiter(self._note_contact)
                if self._deepest is not None:
                    self._keep_contact()
        self._tick += 1
        self._state = self._measure()

    def close(self) -> None:
        """Release the pymunk space; safe to call more than once."""
        self._space = None
        self._flange = self._tool = self._workpiece = None
        self._closed = True

    # ---- extras for tests, plots and benchmarks ------------------------------------------------

    def workpiece_offset(self) -> tuple[float, float]:
        """How far the (moving) workpiece has moved from its start position, in mm."""
        return self._offset(self._tick)

    def insertion_depth(self) -> float:
        """Insertion depth of the peg tip below the hole mouth (insertion world only), in mm."""
        if not hasattr(self.world, "depth"):
            raise BackendError(f"the `{self.world.name}` world has no insertion depth")
        return self.world.depth(self.tool_pose())

    def tool_pose(self) -> Pose:
        """The exact (not quantised) tool tip pose, world frame."""
        x, y = self._tool.position
        ox, oy = self._offset(self._tick)
        return Pose(x + ox, y + oy, self._tool.angle)

    @property
    def stiffness(self) -> tuple[float, float, float]:
        """Spring stiffness of the passive compliance (N/mm, N/mm, N*mm/rad): 1/compliance."""
        return self._k

    @property
    def substeps(self) -> int:
        """Physics substeps per control period."""
        return self._n

    # ---- building ------------------------------------------------------------------------------

    def _configure_robot(self, robot: RobotPlan, opts: dict) -> None:
        if not (robot.rate > 0 and math.isfinite(robot.rate)):
            raise BackendError(f"the control rate must be > 0 Hz, got {robot.rate}")
        if not (robot.omega > 0 and robot.zeta > 0):
            raise BackendError(f"the position loop needs omega > 0 and zeta > 0, got {robot.omega}, {robot.zeta}")
        comp = dict(robot.compliance)
        k = []
        for name in ("x", "y", "az"):
            c = comp.get(name, 1e-4 if name == "az" else 0.32)
            if not (c > 0 and math.isfinite(c)):
                raise BackendError(f"the pymunk world needs a compliance > 0 in `{name}`, got {c}: "
                                   "a rigid contact cannot be simulated")
            k.append(1.0 / c)
        self._k = tuple(k)
        self.period = 1.0 / robot.rate
        rate = float(opts["substep_rate"])
        if not rate > 0:
            raise BackendError(f"substep_rate must be > 0 Hz, got {rate}")
        self._n = max(1, round(rate / robot.rate))
        self._dt = self.period / self._n
        self._omega, self._zeta = robot.omega, robot.zeta
        self._resolution = float(robot.resolution or 0.0)
        angle = float(opts["encoder_angle"])
        self._enc = (math.cos(angle), math.sin(angle))  # encoder axis 1 in world axes
        self._noise_std = float(robot.noise or 0.0)
        if self._resolution < 0 or self._noise_std < 0:
            raise BackendError("resolution and noise must be >= 0")
        # rows: flange velocity over each substep (so the kinematic body arrives), then the end
        # position and velocity; all linear in (p0, v0, u0) for the setpoint u0 held over the
        # period (the ramp column of loop_coefficients is not used: the setpoint steps)
        P = [loop_coefficients(robot.omega, robot.zeta, i * self._dt) for i in range(self._n + 1)]
        rows = [[(b - a) / self._dt for a, b in zip(P[i][0][:3], P[i + 1][0][:3])] for i in range(self._n)]
        rows += [list(P[-1][0][:3]), list(P[-1][1][:3])]
        # a fourth input, minus the workpiece velocity, shifts the flange velocities into the
        # workpiece's frame (see _build_space); the end state stays in the world frame
        self._coef = np.array([row + [1.0 if i < self._n else 0.0] for i, row in enumerate(rows)])
        # the joint servos' own rate, for the position resolution (see _servo_period)
        servo = float(opts["servo_rate"])
        if not (servo >= 0 and math.isfinite(servo)):
            raise BackendError(f"servo_rate must be >= 0 Hz, got {servo}")
        if servo > 0:
            ticks = max(1, round(servo / robot.rate))
            while self._n % ticks:  # a whole number of substeps per servo tick
                ticks -= 1
            self._servo_ticks = ticks
        else:
            self._servo_ticks = 0
        (s11, s12, _, _), (s21, s22, _, _) = loop_coefficients(robot.omega, robot.zeta, self._dt)
        self._sub = ((s11, s12), (s21, s22))
        self._first = True
        self._step_fn = _fast_api() if opts["fast"] else None
        # tool body: the resonance with the stiffest spring at tool_frequency (stable at the
        # substep rate: keep w*dt below 0.4)
        wt = min(float(opts["tool_frequency"]), 0.4 / self._dt)
        self._mass = max(k[0], k[1]) / wt ** 2
        self._inertia = k[2] / wt ** 2
        # the compliance's damping: the robot's time constant tau (robot.damping, s), the same in
        # every direction, so the sensor reads k*(delta + tau*d(delta)/dt) as the compiler models
        # it; a plan without one gets `tool_damping` of critical with this tool
        tau = getattr(robot, "damping", None)
        if tau is None:
            tau = 2.0 * float(opts["tool_damping"]) / wt
        if not (tau >= 0 and math.isfinite(tau)):
            raise BackendError(f"the damping of the compliance must be >= 0 s, got {tau}")
        self._c = (k[0] * tau, k[1] * tau, k[2] * tau)

    def _build_space(self, world: World, opts: dict) -> None:
        space = pymunk.Space()
        space.iterations = 10
        space.collision_slop = world.contact_slop
        space.collision_bias = _BIAS
        start = world.start
        # The workpiece is static in pymunk. A moving workpiece (constant velocity along the
        # tool's start +y) is simulated in the workpiece's own frame instead: the flange is moved
        # by its world motion minus the workpiece's, and poses are shifted back on reading. With
        # no gravity and only relative forces (springs, contacts, friction) this Galilean change
        # of frame is exact, and it spares pymunk re-indexing hundreds of moving segments.
        body = space.static_body
        ax, ay = world.approach_axis
        self._wp_vel = (world.velocity * ax, world.velocity * ay)
        self._minus_wp_vel = (-self._wp_vel[0], -self._wp_vel[1], 0.0)
        shapes = []
        discs = []
        for centre, radius in world.discs:
            disc = pymunk.Circle(body, radius, centre)
            disc.friction = world.friction
            disc.elasticity = 0.0
            shapes.append(disc)
            discs.append(disc)
        round_tool = world.tool.kind == "circle"
        chains = _join_straight_runs(world.collision_chains()) + (() if round_tool else world.hollow_chains())
        for chain in chains:
            closed = len(chain) > 2 and chain[0] == chain[-1]
            pts = list(chain[:-1]) if closed else list(chain)
            n = len(pts)
            segs = range(n) if closed else range(n - 1)
            for i in segs:
                a, b = pts[i], pts[(i + 1) % n]
                seg = pymunk.Segment(body, a, b, 0.0)
                # neighbours keep a tool from catching on the joints between pieces
                prev = pts[(i - 1) % n] if (closed or i > 0) else _open_end(a, b, world.discs)
                nxt = pts[(i + 2) % n] if (closed or i + 2 < n) else _open_end(b, a, world.discs)
                seg.set_neighbors(prev, nxt)
                seg.friction = world.friction
                seg.elasticity = 0.0
                shapes.append(seg)
        space.add(*shapes)
        # tool: dynamic, its centre of gravity at the tip (the compliance centre)
        tool = pymunk.Body(self._mass, self._inertia)
        tool.position = (start.x, start.y)
        tool.angle = start.az
        if world.tool.kind == "circle":
            shape = pymunk.Circle(tool, world.tool.radius)
        else:
            shape = pymunk.Poly(tool, _shrink(world.tool.points, world.tool.radius), radius=world.tool.radius)
        shape.friction = 1.0  # pymunk multiplies the two: the contact has the world's friction
        shape.elasticity = 0.0
        flange = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        flange.position = (start.x, start.y)
        flange.angle = start.az
        kx, ky, kaz = self._k
        cx, cy, caz = self._c
        L = _SPRING_ARM
        # pymunk damps each spring exactly (the relative velocity decays as exp(-c dt / m)), so
        # the nominal damping goes in as it is
        springs = [
            pymunk.DampedSpring(flange, tool, (-L, 0.0), (0.0, 0.0), L, kx, cx),
            pymunk.DampedSpring(flange, tool, (0.0, -L), (0.0, 0.0), L, ky, cy),
            pymunk.DampedRotarySpring(flange, tool, 0.0, kaz, caz),
        ]
        space.add(tool, shape, flange, *springs)
        self._tool_shape = shape
        self._deepest = None
        # only for a round tool: a polygon's sliding contacts are flat, and a peg in a hole must
        # not be pushed into both walls
        self._settle_target = 0.25 * world.contact_slop if world.tool.kind == "circle" else 0.0
        self._space, self._tool, self._flange, self._workpiece = space, tool, flange, body
        self._friction = world.friction
        hollows = [self._hollow(body, tool, hollow, world) for hollow in world.hollows] if round_tool else []
        self._pieces = self._switched_pieces(world, discs, hollows) if round_tool else []
        self._drags = [h for h in self._pieces if h[1] is not None]
        joins = {(round(cx + rr * math.cos(a), 9), round(cy + rr * math.sin(a), 9))
                 for _, _, cx, cy, _, rr, a0, sign, sweep, _, _ in self._pieces for a in (a0, a0 + sign * sweep)}
        self._joins = sorted(joins)  # where the tool tip passes from one piece to the next
        if self._pieces:
            self._switch_pieces(start.x, start.y)
        self._p = [start.x, start.y, start.az]
        self._v = [0.0, 0.0, 0.0]
        self._xd = (start.x, start.y, start.az)
        self._twist = (0.0, 0.0, 0.0)
        self._tick = 0
        params = world.params
        ax, ay = world.approach_axis
        d = params.get("disturbance", 0.0) / params.get("servo_stiffness", 100.0)
        self._dist_offset = (d * ax, d * ay) if d else None
        self._dist_at = params.get("disturbance_at", 0.0)

    # ---- staying in contact on curves ------------------------------------------------------------

    def _note_contact(self, arbiter: pymunk.Arbiter) -> None:
        points = arbiter.contact_point_set
        if not points.points:
            return
        overlap = -min(p.distance for p in points.points)
        if self._deepest is None or overlap > self._deepest[0]:
            sign = 1.0 if arbiter.shapes[0] is self._tool_shape else -1.0  # normal: first -> second
            self._deepest = (overlap, sign * points.normal.x, sign * points.normal.y)

    def _keep_contact(self) -> None:
        """Keep a sliding stylus overlapping its contact by a quarter of the slop.

        A contact solver steps in straight lines, so a tool sliding round a convex curve drifts
        outwards by (v·dt)²/2R per substep. pymunk only pushes overlap out, never in, so the
        overlap shrinks until the contact is lost for one substep; the spring then throws the
        light tool into the surface and the sensor shows a jolt. Topping the overlap up once a
        period (a shift of micrometres, velocity untouched) keeps the contact continuous.
        """
        overlap, nx, ny = self._deepest
        self._deepest = None
        deficit = self._settle_target - overlap
        if deficit > 0:
            x, y = self._tool.position
            self._tool.position = (x + deficit * nx, y + deficit * ny)

    def _hollow(self, body: pymunk.Body, tool: pymunk.Body, hollow, world: World) -> list:
        """A concave arc for a round tool: a slide joint keeping the tool inside the circle.

        pymunk's shapes are all convex, so a concave arc would be straight pieces, and the stylus
        centre path would kink at every joint between them: each kink is a velocity jolt that
        rings the tool's spring-damper, seen as chatter in the measured velocity. The arc's exact
        contact is ``|tip - centre| <= R - r`` (r the stylus radius): a slide joint from the
        centre to the tool tip, one-sided like a contact, acting only while the tool is over the
        arc (:meth:`_switch_pieces`). It holds the tool at the overlap the sliding contacts are
        kept at (the top-up's target), so the force does not step where the arc meets its
        neighbours; ``_HOLD`` less, because a slide joint acts only once it is stretched: switched
        on with the tool exactly at its reach, it would let the tool go for a substep, and the
        spring throws the light tool 0.02 mm into the material (80 mm/s). A joint has no
        friction: with friction a pivot joint with no position correction resists the tool's
        sliding with at most ``friction * N`` (Coulomb), N the joint's force of the last substep.
        """
        centre, radius, angle0, sweep = hollow
        reach = radius - world.tool.radius + self._settle_target - _HOLD
        joint = pymunk.SlideJoint(body, tool, centre, (0.0, 0.0), 0.0, reach)
        joint.error_bias = _BIAS  # the contacts' 5 ms
        drag = None
        if world.friction > 0:
            drag = pymunk.PivotJoint(body, tool, (0.0, 0.0), (0.0, 0.0))
            drag.max_bias = 0.0  # velocity only: friction, no spring back to a place
            drag.max_force = 0.0
        # [joint, drag, centre, radius, start angle, sweep sign, |sweep|] (see _switched_pieces)
        return [joint, drag, centre, radius, angle0, math.copysign(1.0, sweep), abs(sweep)]

    def _switched_pieces(self, world: World, discs: list, hollows: list) -> list:
        """The pieces that act only over their own arc: the discs (with sweeps) and the hollows.

        Each is ``[disc shape or hollow joint, the hollow's friction joint, cx, cy, radius,
        tip-path radius, start angle, sweep sign, |sweep|, acting, is a hollow]``; the tip-path
        radius is where the tool tip runs (``R + r`` round a disc, ``R - r`` in a hollow), for
        finding the joins. Discs without ``disc_sweeps`` are not switched: they act everywhere.
        """
        r = world.tool.radius
        pieces = []
        if len(world.disc_sweeps) == len(discs):
            for disc, ((cx, cy), radius), (angle0, sweep) in zip(discs, world.discs, world.disc_sweeps):
                pieces.append([disc, None, cx, cy, radius, radius + r, angle0, math.copysign(1.0, sweep),
                               abs(sweep), True, False])
        for joint, drag, (cx, cy), radius, angle0, sign, sweep in hollows:
            pieces.append([joint, drag, cx, cy, radius, radius - r, angle0, sign, sweep, False, True])
        return pieces

    def _switch_period(self) -> bool:
        """Once a period: switch the pieces for where the tool is; True when a join is near.

        Near means the tool tip may reach a join within this period (twice the distance it
        would travel at its speed or at the commanded one, whichever is larger, plus 0.5 mm):
        then the pieces are switched before every substep (:meth:`_switch_ahead`).
        """
        tool = self._tool
        x, y = tool.position
        self._switch_pieces(x, y)
        for h in self._drags:
            if h[9]:  # a hollow's Coulomb friction: the normal force of the last substep
                h[1].max_force = self._friction * h[0].impulse / self._dt
        vx, vy = tool.velocity
        cvx, cvy, _ = self._twist
        reach = 0.5 + 2.0 * self.period * math.sqrt(max(vx * vx + vy * vy, cvx * cvx + cvy * cvy))
        reach *= reach
        for jx, jy in self._joins:
            dx, dy = x - jx, y - jy
            if dx * dx + dy * dy < reach:
                return True
        return False

    def _switch_ahead(self) -> None:
        """Before a substep: switch the pieces for where the substep will find the tool.

        pymunk moves the bodies first in a step (by the velocity of the last), then finds the
        contacts there, so the pieces act at the right place within ``_HANDOVER``.
        """
        tool, dt = self._tool, self._dt
        x, y = tool.position
        vx, vy = tool.velocity
        self._switch_pieces(x + vx * dt, y + vy * dt)

    def _switch_pieces(self, x: float, y: float) -> None:
        """Let each disc and hollow act while the tool tip at ``(x, y)`` is over its arc.

        A whole disc would reach a stylus riding the neighbouring piece before the join: the
        stylus overlaps its piece by the top-up's target ``o`` (:meth:`_keep_contact`), and a
        new contact is born at zero overlap, so it met the disc ``sqrt(2·o·(R + r))``, about
        1.4 mm, early, at a 1 degree kink, and the solver's step against the new contact showed
        in the measured velocity: dips of up to 1.7 mm/s at 10 mm/s, 3.3 mm/s at 20 mm/s. Past the
        join the two contacts, a fraction of a degree apart, shared the load for a millimetre
        and held the tool back (0.5 mm/s). Over its own arc only, a disc takes the tool over at
        the join itself, where the pieces' overlapped surfaces are tangent. Both neighbours act
        over ``_HANDOVER`` about the join, so that one of them always holds.

        Over the arc: at a polar angle inside the arc's sweep (widened by ``_HANDOVER``); for a
        hollow also no farther from the centre than the arc (beyond, the tip would be inside the
        material: the sector reaches far past the plate). A disc's rim off its arc lies inside
        the workpiece, where the tool cannot be.
        """
        space = self._space
        tau = 2 * math.pi
        for h in self._pieces:
            part, drag, cx, cy, radius, _, angle0, sign, sweep, on, hollow = h
            dx, dy = x - cx, y - cy
            margin = _HANDOVER / radius
            over = ((math.atan2(dy, dx) - angle0) * sign + margin) % tau <= sweep + 2 * margin
            if hollow:
                over = over and dx * dx + dy * dy <= radius * radius
            if over == on:
                continue
            h[9] = over
            if hollow:
                parts = (part,) if drag is None else (part, drag)
                space.add(*parts) if over else space.remove(*parts)
            else:
                part.filter = _ON if over else _OFF

    # ---- the position resolution ----------------------------------------------------------------

    def _servo_period(self, p, v, prev, new, dx: float, dy: float) -> list[list[float]]:
        """One control period of the joint servos at ``servo_rate``, in encoder counts.

        The interpolator moves the servo setpoint linearly from the last setpoint ``prev`` to the
        new one ``new`` over the period (it arrives at the period's end); each servo tick rounds
        its setpoint to counts and holds it over its substeps. Returns the rows of the held-input
        path: the flange velocity per substep (workpiece frame), then the end position and
        velocity (world frame). ``dx, dy`` is the disturbance offset, not quantised.
        """
        m, per = self._servo_ticks, self._n // self._servo_ticks
        (a, b), (c, d) = self._sub  # one substep of h(s) with a held input: p' = a p + b v + (1-a) u
        wvx, wvy, _ = self._minus_wp_vel
        inv = 1.0 / self._dt
        p, v = list(p), list(v)
        rows = []
        for j in range(1, m + 1):
            f = j / m
            u = [prev[i] + f * (new[i] - prev[i]) for i in range(3)]
            qx, qy = self._quantise(u[0], u[1])
            u[0], u[1] = qx + dx, qy + dy
            for _ in range(per):
                row = []
                for i in range(3):
                    e = p[i] - u[i]
                    pn = u[i] + a * e + b * v[i]
                    v[i] = c * e + d * v[i]
                    row.append((pn - p[i]) * inv)
                    p[i] = pn
                row[0] += wvx
                row[1] += wvy
                rows.append(row)
        rows.append(p)
        rows.append(v)
        return rows

    def _quantise(self, x: float, y: float) -> tuple[float, float]:
        """The nearest encoder lattice point: counts of ``Δx`` along the turned encoder axes."""
        q = self._resolution
        c, s = self._enc
        a, b = c * x + s * y, c * y - s * x  # encoder coordinates
        a, b = q * math.floor(a / q + 0.5), q * math.floor(b / q + 0.5)
        return c * a - s * b, s * a + c * b

    # ---- measurement ---------------------------------------------------------------------------

    def _gauss(self) -> float:
        if self._noise_at >= len(self._noise):
            # drawn in blocks: the same seed gives the same readings, at a fraction of the cost
            self._noise = self._rng.standard_normal(4096).tolist()
            self._noise_at = 0
        self._noise_at += 1
        return self._noise[self._noise_at - 1]

    def _offset(self, tick: int) -> tuple[float, float]:
        """Workpiece displacement after ``tick`` periods (the shift between the two frames)."""
        t = tick * self.period
        return (self._wp_vel[0] * t, self._wp_vel[1] * t)

    def _measure(self) -> State:
        tool = self._tool
        ox, oy = self._offset(self._tick)
        tx, ty = tool.position
        tx, ty = tx + ox, ty + oy
        ta = tool.angle
        tvx, tvy = tool.velocity
        tvx, tvy = tvx + self._wp_vel[0], tvy + self._wp_vel[1]
        tw = tool.angular_velocity
        (fx, fy, fa), (fvx, fvy, fw) = self._p, self._v
        kx, ky, kaz = self._k
        cx, cy, caz = self._c
        # spring-damper wrench in the flange axes, turned into world axes: the force the tool
        # passes to whatever holds it back (the environment), +y pushing towards +y
        c, s = math.cos(fa), math.sin(fa)
        dx, dy, dvx, dvy = fx - tx, fy - ty, fvx - tvx, fvy - tvy
        lx = kx * (c * dx + s * dy) + cx * (c * dvx + s * dvy)
        ly = ky * (-s * dx + c * dy) + cy * (-s * dvx + c * dvy)
        wx, wy = c * lx - s * ly, s * lx + c * ly
        mz = kaz * (fa - ta) + caz * (fw - tw)
        if self._noise_std:
            wx += self._noise_std * self._gauss()
            wy += self._noise_std * self._gauss()
        if self._resolution > 0:
            tx, ty = self._quantise(tx, ty)
        return State(self._tick * self.period, Pose(tx, ty, ta), Twist(tvx, tvy, tw), Wrench(wx, wy, mz),
                     Pose(*self._xd), Pose(fx, fy, fa))


def _open_end(end: tuple[float, float], other: tuple[float, float], discs) -> tuple[float, float]:
    """The neighbour to give a segment's open ``end``: ``end`` itself (a free end cap), unless a disc takes over.

    Where a straight piece ends tangent to a disc (the contour's straights meeting its convex
    arcs), the segment's end cap is a point on the disc's rim. A stylus coming round the disc
    overlaps it by the top-up (:meth:`PymunkBackend._keep_contact`), so it met that cap a quarter
    of a millimetre before the tangent point, head on at 10 mm/s: a dip to 2.6 mm/s, then a
    jolt to 28 mm/s as the spring threw the light tool past it. The straight continuation as the
    neighbour makes pymunk reject cap contacts from beyond the end (chipmunk's ``CircleToSegment``
    end cap test), where the disc, holding the cap on its rim, gives the same contact smoothly.
    """
    ex, ey = end
    dx, dy = ex - other[0], ey - other[1]
    length = math.hypot(dx, dy)
    for (cx, cy), radius in discs:
        rx, ry = ex - cx, ey - cy
        on_rim = abs(math.hypot(rx, ry) - radius) <= 1e-9 * max(1.0, radius)
        if on_rim and length > 0 and abs(rx * dx + ry * dy) <= 1e-9 * radius * length:
            return (ex + dx, ey + dy)
    return end


def _shrink(points, radius: float) -> list[tuple[float, float]]:
    """Move a convex polygon's edges inwards by ``radius`` (pymunk then rounds them back out)."""
    if radius <= 0:
        return list(points)
    n = len(points)
    area = sum(points[i][0] * points[(i + 1) % n][1] - points[(i + 1) % n][0] * points[i][1] for i in range(n))
    sign = 1.0 if area > 0 else -1.0  # counter-clockwise: the inside is on the left
    out = []
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = points[i - 1], points[i], points[(i + 1) % n]
        # inward normals of the two edges meeting at b
        n1 = _unit(-(by - ay) * sign, (bx - ax) * sign)
        n2 = _unit(-(cy - by) * sign, (cx - bx) * sign)
        m = _unit(n1[0] + n2[0], n1[1] + n2[1])
        scale = radius / max(1e-9, m[0] * n1[0] + m[1] * n1[1])
        out.append((bx + m[0] * scale, by + m[1] * scale))
    return out


def _unit(x: float, y: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    return (x / n, y / n)


def _join_straight_runs(chains) -> tuple:
    """The chains, with two-point chains that continue one another end to end along one straight
    line joined into one: the same edge in fewer segments. (A world file may list a straight
    edge as many short segments; pymunk's index of static shapes degrades badly when thousands
    of them lie on one line: 100,000 took 82 s to add.) Every other chain is kept as it is."""
    chains = list(chains)
    pairs = [i for i, c in enumerate(chains) if len(c) == 2 and c[0] != c[1]]
    if len(pairs) < 2:
        return tuple(chains)
    at: dict = {}
    for i in pairs:
        for end in chains[i]:
            at.setdefault(tuple(end), []).append(i)
    used: set = set()

    def straight(a, b, c) -> bool:  # b on the line a-c, between them
        ux, uy, vx, vy = b[0] - a[0], b[1] - a[1], c[0] - b[0], c[1] - b[1]
        return ux * vx + uy * vy > 0 and abs(ux * vy - uy * vx) <= 1e-12 * (ux * ux + uy * uy + vx * vx + vy * vy)

    def extend(first, last, forward: bool):
        """Follow unused straight continuations from ``last`` (away from ``first``)."""
        while True:
            for j in at.get(tuple(last), ()):
                if j in used:
                    continue
                p, q = chains[j]
                nxt = q if tuple(p) == tuple(last) else p
                if straight(first, last, nxt):
                    used.add(j)
                    last = nxt
                    break
            else:
                return last

    joined = {}
    for i in pairs:
        if i in used:
            continue
        used.add(i)
        a, b = chains[i]
        b2 = extend(a, b, True)
        a2 = extend(b2, a, False)
        joined[i] = (a2, b2)
    out = []
    for i, c in enumerate(chains):
        if i in joined:
            out.append(joined[i])
        elif i not in used:
            out.append(c)
    return tuple(out)
