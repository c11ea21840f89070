# backends - the robot side of ctl_lang: the Backend protocol, the pymunk world, the null backend
"""Robot backends (DESIGN.md §6).

``base`` holds the protocol and the values that cross it; ``pymunk_world`` the default planar
world, ``worlds`` its workpieces, ``null`` a backend that does nothing (for benchmarking the
executor). Importing this package does not import pymunk: the backends load on first use, by
name through :func:`load_backend` or as attributes of this package.
"""

from .base import (Backend, BackendError, BackendOptions, Pose, State, Twist, Wrench,
                   available_backends, load_backend)

__all__ = ["Backend", "BackendError", "BackendOptions", "Pose", "State", "Twist", "Wrench",
           "available_backends", "load_backend", "PymunkBackend", "NullBackend"]


def __getattr__(name: str):
    if name == "PymunkBackend":
        from .pymunk_world import PymunkBackend
        return PymunkBackend
    if name == "NullBackend":
        from .null import NullBackend
        return NullBackend
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
