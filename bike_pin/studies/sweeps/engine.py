"""The sweep engine: points run in this process or on a Dask cluster, rows stored as they finish.

Points run on a Dask cluster: by default a :class:`distributed.LocalCluster`
with one single-threaded worker process per core (:func:`start_client`), or an
existing cluster given by its scheduler address.  :func:`run_points` runs any
list of points and hands each row to the caller as it completes;
:func:`sweep` makes the points of a grid or of Latin-hypercube samples, skips
those its store already holds and stores the others (:class:`SweepStore`).
"""
from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence

from ...backends import default_backend
from .options import SweepError, SweepOptions
from .points import Point, make_points, resolve_param_sets
from .rows import PointInterrupted, PointModels, make_row, run_point
from .spec import grid_variations, latin_hypercube
from .store import SweepStore
from .worker import PLUGIN_NAME, ModelCache, run_on_worker, warm_points

#: Dask settings of the local cluster of a sweep.  With one worker per core, whatever CPU the engine's
#: own processes take (scheduler, nannies, workers' event loops) comes out of the points: these cut it
#: (``python benchmarks/run.py --sweep``; workers of an existing cluster take them as environment
#: variables, see the README).
ENGINE_CONFIG = {
    # the workers' statistical profiler samples the running task every 10 ms, for a dashboard view
    "distributed.worker.profile.enabled": False,
    # every process's event-loop health check (default 20 ms)
    "distributed.admin.tick.interval": "200ms",
    # CPU / memory / network counters of every process (default 500 ms)
    "distributed.admin.system-monitor.interval": "5s",
    # the nannies' memory-limit check (default 100 ms)
    "distributed.worker.memory.monitor-interval": "1s",
}


#: Seconds within which an existing Dask scheduler must answer (a refused port, or one that accepts and never
#: answers, fails in this time rather than Dask's 30 s default and its hang).
CONNECT_TIMEOUT = 10.0


def probe(scheduler: str, timeout: float = CONNECT_TIMEOUT) -> None:
    """Check that a TCP scheduler address answers as a Dask scheduler does, within ``timeout`` seconds.

    A Dask listener writes its handshake as soon as it accepts a connection; a refused port, an unknown
    host, or a port that accepts and never writes (Dask's own connect then waits for minutes) is a
    :class:`SweepError`.  Other schemes (``tls://``, ``ws://``...) are left to Dask's connect.
    """
    import socket
    from urllib.parse import urlsplit

    text = scheduler if "://" in scheduler else "tcp://" + scheduler
    parts = urlsplit(text)
    if parts.scheme != "tcp":
        return
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if not host or port is None:
        raise SweepError(f"--scheduler {scheduler}: expected tcp://HOST:PORT")
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, port), timeout=timeout) as sock:
            sock.settimeout(max(deadline - time.monotonic(), 0.01))
            if not sock.recv(1):
                raise OSError("it closed the connection without a word")
    except TimeoutError:
        raise SweepError(f"--scheduler {scheduler}: cannot reach it within {timeout:g} s (no answer)") from None
    except OSError as exc:
        why = exc.strerror or str(exc) or type(exc).__name__
        raise SweepError(f"--scheduler {scheduler}: cannot reach it within {timeout:g} s ({why})") from None


def connect(scheduler: str, timeout: float = CONNECT_TIMEOUT):
    """The client of the Dask scheduler at ``scheduler``; :class:`SweepError` if it does not answer in ``timeout``."""
    from distributed import Client

    probe(scheduler, timeout)
    try:
        return Client(scheduler, timeout=f"{timeout:g}s")
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        why = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise SweepError(f"--scheduler {scheduler}: cannot reach it within {timeout:g} s ({why})") from None


def start_client(workers: int | None, scheduler: str | None):
    """A Dask client and its local cluster, ``(client, cluster or None)``; the caller closes both.

    The client of the scheduler at ``scheduler``, else of a new local cluster of ``workers``
    single-threaded worker processes (default: one per core) with :data:`ENGINE_CONFIG`.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        return connect(scheduler), None
    n = int(workers) if workers else (os.cpu_count() or 1)
    if n < 1:
        raise SweepError(f"--workers must be >= 1, got {workers}")
    import dask

    with dask.config.set(ENGINE_CONFIG):
        # Dask's own error logs of a worker's death (the scheduler's failed sends to it, its cancelled tasks)
        # are silenced: the sweep says it in one line (WorkerDeaths) and reruns or reports the point
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.CRITICAL)
    return Client(cluster), cluster


class WorkerDeaths(logging.Handler):
    """One line on ``stream`` for each worker process of a local cluster that dies (its nanny's log record).

    Attached to the ``distributed.nanny`` logger while a sweep runs on the cluster it started
    (:func:`run_points`): the nanny restarts the worker, Dask runs the point it was computing again
    on another worker (or, after its retries, the point is reported lost), the finished points are
    stored; the user sees this line rather than Dask's tracebacks.
    """

    def __init__(self, stream=None):
        super().__init__(logging.INFO)
        self.stream = stream
        self.deaths: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        msg = record.getMessage()
        if not msg.startswith("Worker process ") or not ("killed" in msg or "exited" in msg):
            return
        self.deaths.append(msg)
        stream = self.stream if self.stream is not None else sys.stderr
        print(f"bike_pin: sweep: a worker died ({msg[0].lower() + msg[1:]}); its nanny restarts it, the point "
              "it ran runs again on another worker (lost if it kills workers again), the finished points are kept",
              file=stream, flush=True)


def register_plugin(client, plugin) -> None:
    """Register the sweep's worker plugin; a worker that dies meanwhile does not end the sweep.

    The scheduler stores the plugin before it sends it to the workers, so the workers that join later
    (the nanny's restart of the dead one) get it; only the broadcast to the dead worker fails, with a
    closed connection (``OSError``).  The points then run on the workers that have it.
    """
    try:
        client.register_plugin(plugin, name=PLUGIN_NAME)
    except OSError:
        if PLUGIN_NAME not in client.run_on_scheduler(_scheduler_plugins):
            raise


def _scheduler_plugins(dask_scheduler=None) -> list:
    return list(dask_scheduler.worker_plugins)


def run_points(points: Sequence[Point], finished: Callable[[dict], None], *, workers: int | None = None,
               scheduler: str | None = None, client=None, isolate: bool = True,
               advance: Callable[[], None] | None = None) -> dict[str, str]:
    """Run ``points``; ``finished(row)`` is called in this process with each row as its point completes.

    Parameters
    ----------
    points : sequence of Point
    finished : callable ``(row) -> None``
        Takes each row (an exception it raises on a cluster loses the point: it is not stored).
    workers, scheduler, client : optional
        Where the points run: ``workers = 0`` (without a scheduler or a client) in this process;
        else on ``client``, on the scheduler at ``scheduler``, or on a local cluster of ``workers``
        worker processes (default: one per core) started and shut down here (:func:`start_client`).
    isolate : bool
        On a cluster, each worker runs its points in a point process (:class:`ModelCache`).
    advance : callable ``() -> None``, optional
        Called after each point, finished or lost (a progress bar's ``update``).

    Returns
    -------
    dict
        The points lost to a dead worker or an interrupted run: key -> what happened.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C (or a point interrupted in this process), after shutting down the cluster started here.
    """
    lost: dict[str, str] = {}
    if not points:
        return lost
    own = deaths = None
    try:
        if workers == 0 and scheduler is None and client is None:
            cache = PointModels()
            for p in points:
                try:
                    finished(run_point(p, cache))
                except PointInterrupted:
                    raise KeyboardInterrupt from None
                if advance is not None:
                    advance()
        else:
            from distributed import as_completed

            if client is None:
                client, cluster = start_client(workers, scheduler)
                own = (client, cluster)
                if cluster is not None:
                    deaths = WorkerDeaths()
                    logging.getLogger("distributed.nanny").addHandler(deaths)
            # the workers' one-time costs (imports, models, loop extensions, design) before the first point
            register_plugin(client, ModelCache(isolate=isolate, warm=warm_points(points)))
            futs = {client.submit(run_on_worker, p, key=f"bike_pin-point-{p.key}", pure=False): p for p in points}
            for fut in as_completed(futs):
                p = futs[fut]
                try:
                    finished(fut.result())
                except KeyboardInterrupt:
                    raise
                except Exception as exc:  # noqa: BLE001 - a dead worker or an interrupted run: not stored
                    lost[p.key] = f"{type(exc).__name__}: {exc}"
                if advance is not None:
                    advance()
                fut.release()
    finally:
        if deaths is not None:
            logging.getLogger("distributed.nanny").removeHandler(deaths)
        if own is not None:
            c, cluster = own
            try:
                c.close()
            finally:
                if cluster is not None:
                    cluster.close()
    return lost


def _default_params(scenario: str) -> str:
    """The parameter set of ``scenario`` when none is given (the scenario's own default)."""
    from ...scenarios import DEFAULT_PARAMS

    return DEFAULT_PARAMS[scenario]


def sweep(scenario: str, params: Sequence | None = None, *, grid: Mapping[str, Sequence] | None = None,
          samples: int | None = None, seed: int | None = None,
          ranges: Mapping[str, tuple[float, float]] | None = None, fixed: Mapping | None = None,
          out=None, workers: int | None = None, scheduler: str | None = None, client=None,
          progress: bool = False, on_result: Callable[[dict], None] | None = None,
          backend: str | None = None, bp_data=None, lean_rider: bool = False, isolate: bool = True):
    """Run ``scenario`` over parameter sets and settings; the table of every point.

    A sweep is the product of parameter sets and settings (a grid, or seeded
    Latin-hypercube samples); each point is one scenario run.  Every row is
    keyed by a stable hash of (scenario, full parameter set, every setting with
    defaults filled in), so rerunning the same sweep computes only the missing
    points.  A run that ends early (fell, controller event) or whose scenario
    rejects its settings is a row with its status; a point whose worker died or
    that was interrupted is not stored, and the next run computes it.

    Parameters
    ----------
    scenario : str
        A key of :data:`bike_pin.scenarios.SCENARIOS`.
    params : sequence of str or BicycleParams, optional
        Parameter sets (presets, TOML files, ``bicycleparameters:NAME[+RIDER]``,
        parameter objects); the sweep is their product with the settings.
        Default: the scenario's own (``seed``; ``meijaard2007`` for ``free``).
    grid : mapping name -> values, optional
        The full grid of these settings (values parsed, e.g. by :func:`parse_grid`).
    samples, seed, ranges : optional
        Instead of ``grid``: ``samples`` Latin-hypercube points in the box
        ``ranges`` (name -> (low, high)), seeded by ``seed``.
    fixed : mapping, optional
        Settings that hold for every point.
    out : path
        Sweep directory; results go to the Parquet dataset ``out/points``.
    workers : int, optional
        Worker processes of the local cluster (default: one per core); 0
        runs the points in this process, without Dask.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``) instead of a local cluster.
    client : distributed.Client, optional
        An existing client (the caller keeps it open).
    progress : bool
        Show a progress bar (tqdm) on stderr.
    on_result : callable ``(row) -> None``, optional
        Called in the client after each point is stored.
    backend : {"compiled", "numpy"}, optional
        Dynamics backend of the workers' models (default: the workers'
        default).  It is recorded per row but is not part of a point's key:
        both backends compute the same runs (to round-off), so a rerun with
        the other backend resumes.
    bp_data, lean_rider : optional
        For the ``bicycleparameters:`` specs of ``params``: their data
        directory and the leaning-rider split (:func:`resolve_param_sets`).
    isolate : bool
        Each worker runs its points in a point process, a plain child process
        (:class:`ModelCache`), instead of in its task thread beside its event
        loop; the rows are the same (the benchmark compares both).

    ``workers``, ``scheduler``, ``samples``, ``seed``, ``isolate`` and ``backend`` are checked by
    :class:`SweepOptions` (the ranges of ``bike-pin sweep``'s flags).

    Returns
    -------
    pandas.DataFrame
        One row per point in sweep order (``key``, ``scenario``, ``params``,
        ``params_name``, every option, then :data:`RESULT_COLUMNS`);
        ``df.attrs["summary"]`` holds ``points, computed, resumed, not_finished,
        not_finished_by_status, failed, lost, wall_s, out``: ``not_finished``
        counts the points whose run did not finish (a fall, a controller event,
        an ``"error"`` row, a lost point), broken down by status in
        ``not_finished_by_status``; ``failed`` counts status ``"failed"`` only
        (integration failures); ``lost`` the points lost to a dead worker or an
        interrupt (:func:`status_counts`).
        Points lost to a dead worker are rows with status ``"lost"`` (not stored: a rerun computes them).

    Raises
    ------
    SweepError
        Bad specification.
    KeyboardInterrupt
        On Ctrl-C, after the finished points are stored and the cluster is shut down.
    """
    wall0 = time.perf_counter()
    if out is None:
        raise SweepError("a sweep needs an output directory (out=...)")
    if grid and (samples is not None or ranges):
        raise SweepError("give either a grid or samples with ranges, not both")
    if samples is not None or ranges:
        if seed is None:
            raise SweepError("Latin-hypercube samples need a seed (--seed S) to be reproducible and resumable")
        variations = latin_hypercube(ranges or {}, samples if samples is not None else 0, seed)
    else:
        empty = [k for k, vals in (grid or {}).items() if hasattr(vals, "__len__") and len(vals) == 0]
        if empty:
            raise SweepError(f"grid {', '.join(empty)}: no values (give at least one)")
        variations = grid_variations(grid or {})
    if scheduler and (workers is not None or client is not None):
        raise SweepError("give either --scheduler or --workers, not both")
    opts = SweepOptions(workers=workers, scheduler=scheduler, samples=samples, seed=seed, isolate=isolate,
                        backend=backend)
    if params is None:
        params = [_default_params(scenario)]
    elif isinstance(params, str):
        params = [params]
    if opts.backend is None:
        default_backend()  # $BIKE_PIN_BACKEND checked here too, not only where a model is built
    psets = resolve_param_sets(params, bp_data=bp_data, lean_rider=lean_rider)
    points = make_points(scenario, psets, variations, fixed, opts.backend)
    own_client = None
    if opts.scheduler is not None and client is None:
        # reached before anything is written: an unreachable scheduler leaves no OUT/points/
        client = own_client = connect(opts.scheduler)
    try:
        return _sweep_points(scenario, points, grid, ranges, out, client, opts, progress, on_result, wall0)
    finally:
        if own_client is not None:
            own_client.close()


def _sweep_points(scenario, points, grid, ranges, out, client, opts, progress, on_result, wall0):
    """The rest of :func:`sweep`: resume from the store, run what is left, the table and its summary."""
    import pandas as pd

    store = SweepStore(out)
    store.check_writable()  # a read-only OUT/points is an error before any point runs, not after the first
    done = store.load()
    have = set(done["key"]) if len(done) else set()
    todo = [p for p in points if p.key not in have]
    resumed = len(points) - len(todo)
    rows: dict[str, dict] = {}

    def finished(row):
        store.add(row)
        rows[row["key"]] = row
        if on_result is not None:
            on_result(row)

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(points), initial=resumed, desc=f"sweep {scenario}", unit="pt", file=sys.stderr,
                   dynamic_ncols=True)
    try:
        lost = run_points(todo, finished, workers=opts.workers, scheduler=None if client else opts.scheduler,
                          client=client,
                          isolate=opts.isolate, advance=bar.update if bar is not None else None)
        if not lost:
            store.compact()
    finally:
        if bar is not None:
            bar.close()
    table = store.load()
    by_key = {k: i for i, k in enumerate(table["key"])} if len(table) else {}
    recs = []
    for p in points:
        if p.key in by_key:
            rec = table.iloc[by_key[p.key]].to_dict()
            # a design equal to its base set is the base set's point, maybe stored by a sweep without design
            rec.update((name, float(v)) for name, v in p.pset.design)
            recs.append(rec)
        else:
            r = make_row(p, {"status": "lost", "message": lost.get(p.key, "not computed")})
            r["worker"] = ""
            recs.append(r)
    df = pd.DataFrame(recs)
    df.attrs["swept"] = list(grid or ranges or {})
    df.attrs["summary"] = {"points": len(points), "computed": len(rows), "resumed": resumed,
                           **status_counts(df["status"] if len(df) else []),
                           "lost": len(lost), "wall_s": time.perf_counter() - wall0, "out": str(out)}
    return df


#: The statuses of a run that finished: ``finished``, and ``steady`` (a cruise that reached its steady state).
FINISHED = ("finished", "steady")


def status_counts(statuses) -> dict:
    """The counts of a sweep's summary, in the status vocabulary.

    ``not_finished`` (every point whose status is not in :data:`FINISHED`), ``not_finished_by_status`` (status ->
    count, sorted) and ``failed`` (status ``failed`` only: integration failures).
    """
    by: dict[str, int] = {}
    for s in statuses:
        if s not in FINISHED:
            by[str(s)] = by.get(str(s), 0) + 1
    return {"not_finished": sum(by.values()), "not_finished_by_status": dict(sorted(by.items())),
            "failed": by.get("failed", 0)}


__all__ = ["CONNECT_TIMEOUT", "ENGINE_CONFIG", "FINISHED", "WorkerDeaths", "connect", "probe", "register_plugin",
           "run_points", "start_client", "status_counts", "sweep"]
