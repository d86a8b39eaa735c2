"""The point process of a sweep worker: a plain Python process that runs points, one at a time.

A Dask worker runs its tasks in a thread beside its event loop (heartbeats,
monitors, the comms), and the points' Python code there ran 10-20 % slower
than the same code alone in a process with Dask's default settings, a few per
cent with :data:`bike_pin.studies.sweeps.ENGINE_CONFIG` (``benchmarks/run.py
--sweep`` measures both).  :class:`bike_pin.studies.sweeps.ModelCache` therefore hands each point
to a child process of the worker started with this module
(``python -m bike_pin.studies.sweeps.point_process``): the worker's task thread waits
on a pipe, GIL released, while the child runs the point with nothing else in
it.  One finished point is still one task result, stored by the client as
before; the child keeps its own model cache, so a worker still builds each
parameter set's model once.

Protocol: pickled messages on the child's stdin and stdout; the child answers
every point with ``("ok", row, builds)`` or ``("error", exception, builds)``,
``builds`` being the number of models it has built; a message ``("warm", points)`` runs the
warm-up points (:func:`bike_pin.studies.sweeps.worker.warm_point`) and is answered
``("ok", None, builds)``.  Anything else the
point's code writes to stdout goes to stderr.  The child ends when its stdin
closes, or within :data:`WATCH_INTERVAL` of its parent's death (a killed
worker leaves no orphan computing on).
"""
from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
import time

#: How often the point process checks that its worker is alive [s].
WATCH_INTERVAL = 0.5


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(WATCH_INTERVAL)
        if os.getppid() != parent:
            os._exit(1)


def _picklable(exc: BaseException) -> BaseException:
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # noqa: BLE001 - an exception that does not pickle is sent as its text
        return RuntimeError(f"{type(exc).__name__}: {exc}")


def _send(out, msg) -> None:
    """Write one answer; a worker that died while this process ran (its pipe closed) ends it, silently.

    The worker's death is the sweep's to report (its point is run again elsewhere or reported lost): a
    traceback of this process on the terminal would only say the same thing louder.
    """
    try:
        pickle.dump(msg, out, protocol=pickle.HIGHEST_PROTOCOL)
        out.flush()
    except BrokenPipeError:
        os._exit(1)  # no flush at exit either: the pipe is gone


def serve(inp, out) -> int:
    """Answer points read from ``inp`` on ``out`` until ``inp`` ends (binary streams); the exit status."""
    from .rows import PointModels, run_point

    cache = PointModels()
    while True:
        try:
            point = pickle.load(inp)
        except EOFError:
            return 0
        if isinstance(point, tuple) and point and point[0] == "warm":
            # the one-time costs of the sweep's points (bike_pin.studies.sweeps.worker.warm_point)
            for p in point[1]:
                try:
                    run_point(p, cache)
                except BaseException:  # noqa: BLE001, S112 - the real point reports what fails
                    continue
            _send(out, ("ok", None, cache.builds))
            continue
        try:
            msg = ("ok", run_point(point, cache), cache.builds)
        except BaseException as exc:  # noqa: BLE001 - every failure goes back to the worker, which raises it
            msg = ("error", _picklable(exc), cache.builds)
        _send(out, msg)


def main() -> int:
    # the protocol owns the original stdout; prints of the point's code go to stderr
    out = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    # Ctrl-C reaches the whole process group: the client answers it (it stores what finished and shuts the
    # cluster down, which ends this process); a point running here at that moment ends "interrupted" and is
    # not stored
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True, name="watch-parent").start()
    return serve(sys.stdin.buffer, out)


if __name__ == "__main__":
    sys.exit(main())
