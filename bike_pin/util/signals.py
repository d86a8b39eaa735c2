"""Termination signals as interrupts: ``kill PID`` stops a run as Ctrl-C does, and what was computed is kept."""
from __future__ import annotations


class Interrupted(KeyboardInterrupt):
    """A termination signal turned into an interrupt (see :func:`signals_as_interrupts`).

    A run stopped by it ends with status ``"interrupted"``, as with Ctrl-C,
    and keeps what it computed.
    """

    def __init__(self, signum: int):
        import signal

        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.signame = signal.Signals(signum).name


#: The signals :class:`signals_as_interrupts` turned into interrupts in this process, in order.  Code
#: that calls into a library which catches exceptions raised in its Python callbacks (CasADi's IPOPT
#: iteration callback turns one into ``NonIpopt_Exception_Thrown`` and returns) compares its length
#: before and after the call and re-raises (:func:`raise_if_interrupted`).
RECEIVED: list[int] = []


def raise_if_interrupted(mark: int) -> None:
    """Raise :class:`Interrupted` if a signal arrived since ``len(RECEIVED)`` was ``mark``."""
    if len(RECEIVED) > mark:
        raise Interrupted(RECEIVED[-1])


class signals_as_interrupts:
    """Context manager: raise :class:`Interrupted` on SIGINT, SIGTERM and SIGHUP (main thread only).

    Used by the CLI so that ``kill PID`` stops a run as Ctrl-C does: the
    computed part is kept and saved.  ``received`` holds the first signal
    number that arrived (or None).  Restores the previous handlers on exit.
    """

    def __init__(self, signums=None):
        import signal

        if signums is None:
            signums = [signal.SIGINT, signal.SIGTERM] + ([signal.SIGHUP] if hasattr(signal, "SIGHUP") else [])
        self.signums = list(signums)
        self.received: int | None = None
        self._old: dict = {}

    def _handler(self, signum, frame):
        if self.received is None:
            self.received = signum
        RECEIVED.append(signum)
        raise Interrupted(signum)

    def __enter__(self):
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sn in self.signums:
                self._old[sn] = signal.signal(sn, self._handler)
        return self

    def __exit__(self, *exc):
        import signal

        for sn, h in self._old.items():
            signal.signal(sn, h)
        self._old.clear()
        return False
