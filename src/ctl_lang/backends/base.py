# base.py - the Backend protocol and the immutable values that cross it
"""What a robot backend must do for the ctl_lang executor (DESIGN.md §6).

The executor knows nothing of pymunk or of any robot: it talks to an object with this shape::

    backend.space              "planar" (x, y, az) or "spatial" (x, y, z, ax, ay, az: the *6 values)
    backend.period             control period in s (1 / rate)
    backend.reset(options)     put the world in its start state; options: BackendOptions
    backend.read() -> State    time, tool pose and twist (world frame), wrench at the tool (world)
    backend.command(twist)     the desired tool twist (world frame) for the coming period
    backend.step()             advance one control period
    backend.close()            release resources; safe to call twice

Backends are found by name in the entry-point group ``ctl_lang.backends`` (see
:func:`load_backend`), so another package can add one without touching ctl_lang.

Sign convention: ``Wrench`` is the force the tool exerts on the environment, in world axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple, Optional, Protocol, runtime_checkable

__all__ = ["Pose", "Twist", "Wrench", "State", "Pose6", "Twist6", "Wrench6", "State6",
           "BackendOptions", "Backend", "BackendError", "BackendFault", "load_backend", "available_backends",
           "SIMULATORS", "simulator_for"]


class Pose(NamedTuple):
    """Planar pose in world coordinates."""

    x: float = 0.0  # mm
    y: float = 0.0  # mm
    az: float = 0.0  # rad, about the plane normal (counter-clockwise)


class Twist(NamedTuple):
    """Planar velocity."""

    vx: float = 0.0  # mm/s
    vy: float = 0.0  # mm/s
    wz: float = 0.0  # rad/s


class Wrench(NamedTuple):
    """Planar wrench the tool exerts on the environment."""

    fx: float = 0.0  # N
    fy: float = 0.0  # N
    mz: float = 0.0  # N*mm


class State(NamedTuple):
    """One reading of the backend."""

    t: float  # s since reset
    pose: Pose  # tool pose (measured: quantised when a resolution is set)
    twist: Twist  # measured tool twist
    wrench: Wrench  # force sensor reading (noise included)
    commanded: Pose = Pose()  # the position setpoint the backend integrates from the twists
    flange: Pose = Pose()  # the robot flange (before the passive compliance), where known


# ---- the spatial protocol (DESIGN.md §8) -------------------------------------------------------
# A spatial backend (``space = "spatial"``) takes and gives these instead of the planar values.
# World axes: at reset the tool's axes are the world's (+y pointing at the workpiece, +z at the
# table of the 3-D worlds) and the tool tip is at the origin, so positions read from the start.

class Pose6(NamedTuple):
    """Spatial pose of the tool tip in world coordinates.

    Angles are fixed-axis rotations about world x, then y, then z: ``R = Rz(az)·Ry(ay)·Rx(ax)``
    (the convention of ``orientation fixed to world (ax, ay, az)``).
    """

    x: float = 0.0  # mm
    y: float = 0.0  # mm
    z: float = 0.0  # mm
    ax: float = 0.0  # rad
    ay: float = 0.0  # rad
    az: float = 0.0  # rad


class Twist6(NamedTuple):
    """Spatial velocity of the tool tip, world axes."""

    vx: float = 0.0  # mm/s
    vy: float = 0.0
    vz: float = 0.0
    wx: float = 0.0  # rad/s
    wy: float = 0.0
    wz: float = 0.0


class Wrench6(NamedTuple):
    """Spatial wrench the tool exerts on the environment, world axes, moment about the tool tip."""

    fx: float = 0.0  # N
    fy: float = 0.0
    fz: float = 0.0
    mx: float = 0.0  # N*mm
    my: float = 0.0
    mz: float = 0.0


IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


class State6(NamedTuple):
    """One reading of a spatial backend (the first five fields line up with :class:`State`)."""

    t: float  # s since reset
    pose: Pose6  # tool tip pose (measured)
    twist: Twist6  # measured tool twist
    wrench: Wrench6  # force/torque sensor reading (noise included)
    commanded: Pose6 = Pose6()  # the position setpoint integrated from the twists
    flange: Pose6 = Pose6()  # the robot flange (before the compliant wrist)
    rotation: tuple = IDENTITY  # tool orientation as a row-major 3x3 matrix (tool axes in world)
    joints: tuple = ()  # joint angles q1..q6 in rad on an arm; () for `arm point`


@dataclass(frozen=True)
class BackendOptions:
    """Everything a backend needs to know from the program (canonical units).

    ``robot`` and ``world`` are the plan's RobotPlan and WorldPlan; ``seed`` makes noise
    reproducible; ``base_dir`` resolves a user world file relative to the program.
    """

    robot: Any
    world: Any
    seed: int = 0
    base_dir: Optional[str] = None
    extra: dict = field(default_factory=dict)


class BackendError(RuntimeError):
    """A backend could not be created or configured (bad world file, unknown world, ...)."""


class BackendFault(RuntimeError):
    """A backend's own supervision tripped while running: the executor makes a safe stop.

    ``kind`` is the short cause the run reports (``joint limit``, ``joint speed limit``,
    ``singularity``, ``reach``, ...); the message says what happened and names the joint.
    Raise it from ``read()``, ``command()`` or ``step()``.
    """

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind
        self.message = message


@runtime_checkable
class Backend(Protocol):
    """The narrow protocol between the executor and a robot (simulated or real)."""

    space: str
    period: float

    def reset(self, options: BackendOptions) -> None: ...

    def read(self) -> State: ...

    def command(self, twist: Twist) -> None: ...

    def step(self) -> None: ...

    def close(self) -> None: ...


GROUP = "ctl_lang.backends"


#: The built-in simulator of each space: what `ctl run`, `ctl repl`, `ctl sweep` and `ctl
#: reproduce` drive when no ``--backend`` is given.
SIMULATORS = {"planar": "pymunk", "spatial": "mujoco"}


def simulator_for(space: Optional[str]) -> str:
    """The backend name of the built-in simulator of ``space`` (planar when None)."""
    return SIMULATORS[space or "planar"]


def available_backends() -> list[str]:
    """Names of the installed backends."""
    from importlib.metadata import entry_points
    return sorted(ep.name for ep in entry_points(group=GROUP))


def load_backend(name: str = "pymunk", **kwargs) -> Backend:
    """Create the backend registered under ``name`` in the ``ctl_lang.backends`` group."""
    from importlib.metadata import entry_points
    found = [ep for ep in entry_points(group=GROUP) if ep.name == name]
    if not found:
        names = ", ".join(available_backends()) or "none"
        raise BackendError(f"unknown backend `{name}` (installed: {names})")
    factory = found[0].load()
    return factory(**kwargs)
