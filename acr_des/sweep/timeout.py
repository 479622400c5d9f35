"""A wall-clock limit on one replicate: ``with wall_limit(seconds):`` raises ReplicateTimeout past it.

In the main thread (the process pool's workers, a sequential sweep) a SIGALRM timer raises the
exception; in another thread (a Dask worker's) a timer thread raises it asynchronously in
the running thread. Either way the simulation is pure Python, so the exception arrives within
a bytecode or two, and the half-run model is discarded.
"""

from __future__ import annotations

import ctypes
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


class ReplicateTimeout(Exception):
    """A replicate ran past its wall-clock limit."""


@contextmanager
def wall_limit(seconds: float | None) -> Iterator[None]:
    """Raise ReplicateTimeout in the block once it has run ``seconds`` of wall-clock time (None: no limit).

    The main thread uses a SIGALRM timer; any other thread gets the exception raised in it by a
    timer thread.
    """
    if seconds is None:
        yield
        return
    message = f"the replicate ran past time_limit_s = {seconds:g} s of wall-clock time"
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):
        with _alarm(seconds, message):
            yield
    else:
        with _async_raise(seconds, message):
            yield


@contextmanager
def _alarm(seconds: float, message: str) -> Iterator[None]:
    def on_alarm(signum: int, frame: Any) -> None:
        raise ReplicateTimeout(message)

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@contextmanager
def _async_raise(seconds: float, message: str) -> Iterator[None]:
    target = threading.get_ident()
    fired = threading.Event()
    lock = threading.Lock()
    active = [True]

    def fire() -> None:
        with lock:
            if active[0]:
                fired.set()
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(target), ctypes.py_object(ReplicateTimeout))

    timer = threading.Timer(seconds, fire)
    timer.daemon = True
    timer.start()
    try:
        yield
    except ReplicateTimeout:
        raise ReplicateTimeout(message) from None
    finally:
        with lock:
            active[0] = False
        timer.cancel()
        if fired.is_set():  # the exception may still be pending in this thread: clear it
            ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(target), None)
