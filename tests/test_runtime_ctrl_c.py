# test_runtime_ctrl_c.py - Ctrl-C during a run is never lost, even inside a backend's C callback
import signal
import threading

from ctl_lang.runtime import execute
from ctl_lang.runtime.supervise import CtrlC

from runtime_fakes import SpringWall, force, move, plan, until, vel

PRESS = [vel("x", 0.0), force("y", 10.0), vel("az", 0.0)]


class CallbackWall(SpringWall):
    """A wall whose step runs Python code the way a C library calls back into it (cffi): an
    exception raised there is printed and dropped. At step ``at`` a SIGINT arrives inside it."""

    def __init__(self, at: int, presses: int = 1, **kw):
        super().__init__(wall=20.0, **kw)
        self.at, self.presses, self.swallowed = at, presses, 0

    def step(self) -> None:
        if self.k == self.at:
            for _ in range(self.presses):
                try:  # what cffi does around a Python callback
                    signal.raise_signal(signal.SIGINT)  # delivered now, to this thread
                except BaseException:
                    self.swallowed += 1
        super().step()


def long_press():
    return plan(move(PRESS, until(("time > 20 s", "done"))))


def test_ctrl_c_inside_a_backend_callback_still_stops_the_run_safely():
    backend = CallbackWall(at=30)
    r = execute(long_press(), backend)
    assert backend.swallowed == 0  # the handler only noted the Ctrl-C: nothing for cffi to drop
    assert r.outcome == "stopped" and r.cause == "interrupted" and "Ctrl-C" in r.message
    assert r.moves[-1].outcome == "stopped"
    assert len(r.trace) == 31  # stopped at the end of the tick it came in, not at 20 s
    assert tuple(backend.commands[-1]) == (0.0, 0.0, 0.0)


def test_a_second_ctrl_c_raises_at_once_and_the_stop_still_happens():
    backend = CallbackWall(at=30, presses=2)
    r = execute(long_press(), backend)
    assert backend.swallowed == 1  # the second press raised (here, into the callback)
    assert r.cause == "interrupted" and len(r.trace) == 31
    assert tuple(backend.commands[-1]) == (0.0, 0.0, 0.0)


def test_the_sigint_handler_is_restored_after_the_run_and_after_a_stop():
    before = signal.getsignal(signal.SIGINT)
    execute(long_press(), CallbackWall(at=30))
    execute(plan(move(PRESS, until(("time > 0.2 s", "done")))), SpringWall(wall=20.0))
    assert signal.getsignal(signal.SIGINT) is before


def test_ctrl_c_outside_the_main_thread_and_over_an_ignored_sigint_is_left_alone():
    seen = []

    def other():
        with CtrlC() as c:
            seen.append(signal.getsignal(signal.SIGINT) is not c._on_sigint)
    t = threading.Thread(target=other)
    t.start()
    t.join()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with CtrlC():
            seen.append(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert seen == [True, True]
