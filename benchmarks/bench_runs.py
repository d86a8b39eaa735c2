"""Whole runs: an unforced 10 s run, the 20 s propulsion scenario on both backends and both loops, the run as a
user starts it (a whole ``bike-pin`` process; a warm API call), with resistance, and the 441-point gait map."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: Repetitions of each whole-run row (the median is reported).
RUN_REPEATS = 3
#: The gait map of the sweep row: 21 x 21 points of 20 s, as `make gait-maps` draws them.
SWEEP_441_GRID = {"amplitude": [round(0.2 + 0.015 * i, 6) for i in range(21)],
                  "frequency": [round(0.6 + 0.05 * i, 6) for i in range(21)]}


def _children_cpu() -> float:
    """CPU time (user + system) of the finished child processes so far [s]."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _row(wall: float, sim_s: float, nfev: int, **extra) -> dict:
    return {"wall_s": wall, "rhs_evaluations": int(nfev), "realtime_factor": sim_s / wall, **extra}


def _propulsion_schedule(model, **kw):
    # the schedule of bike_pin.scenarios.propulsion.run_propulsion (to run it on a chosen loop)
    from bike_pin.control import make_io_law
    from bike_pin.scenarios.gait import balancing_gain, gait_segment, initial_state, limited
    from bike_pin.scenarios.options import PropulsionOptions
    from bike_pin.simulation import Segment

    opts = PropulsionOptions.from_mapping(kw)
    q0, v0 = initial_state(model, opts)
    K = balancing_gain(model)
    segs = [gait_segment(model, opts, K), Segment(opts.duration, make_io_law(model, "io-phi-rho"), "io-phi-rho")]
    return q0, v0, limited(model, segs, opts)


def bench_runs(out: dict) -> None:
    """The rows ``simulate`` of ``out`` (the compiled ones unless ``out['notes']`` says the backend is missing)."""
    from bike_pin import build_model
    from bike_pin.kinematics import reference_configuration
    from bike_pin.scenarios import run
    from bike_pin.scenarios.options import PropulsionOptions
    from bike_pin.scenarios.resistance import scenario_model
    from bike_pin.simulation import simulate

    for backend in ("numpy", "compiled"):
        if backend == "compiled" and "compiled" in out["notes"]:
            continue
        tag = "" if backend == "numpy" else " compiled loop"
        os.environ["BIKE_PIN_BACKEND"] = backend
        try:
            m = build_model("meijaard2007")
            v0 = np.array([0.5, -4.6 / 0.3, 0.0])
            simulate(m, reference_configuration(m), v0, 0.5)  # warm-up
            walls = []
            for _ in range(RUN_REPEATS):
                r = simulate(m, reference_configuration(m), v0, 10.0, rtol=1e-9, atol=1e-10)
                walls.append(r.wall_time_s)
            out["simulate"][f"free/meijaard2007 10 s{tag}"] = _row(float(np.median(walls)), 10.0, r.rhs_evaluations)
            walls = []
            for _ in range(RUN_REPEATS):
                r, s = run("propulsion", "seed")
                walls.append(r.wall_time_s)
            assert backend == "numpy" or r.meta.get("loop") == "compiled", r.meta
            out["simulate"][f"propulsion/seed 20 s{tag}"] = _row(float(np.median(walls)), 20.0, r.rhs_evaluations,
                                                                 final_speed=s["final_speed"])
            if backend == "compiled":
                # the same run on the compiled backend's dynamics, stepped from Python (the reference loop)
                ms = build_model("seed")
                q0, v0s, segs = _propulsion_schedule(ms)
                walls = []
                for _ in range(RUN_REPEATS):
                    r = simulate(ms, q0, v0s, segments=segs, loop="python")
                    walls.append(r.wall_time_s)
                out["simulate"]["propulsion/seed 20 s compiled backend, python loop"] = _row(
                    float(np.median(walls)), 20.0, r.rhs_evaluations,
                    final_speed=float(ms.forward_speed(r.v[-1])))
                # with the road's resistance, both loops
                mr = scenario_model("seed", PropulsionOptions(resistance="road"))
                q0, v0s, segs = _propulsion_schedule(mr, resistance="road")
                for loop in ("compiled", "python"):
                    walls = []
                    for _ in range(RUN_REPEATS):
                        r = simulate(mr, q0, v0s, segments=segs, loop=loop)
                        walls.append(r.wall_time_s)
                    out["simulate"][f"propulsion/seed 20 s road resistance, {loop} loop"] = _row(
                        float(np.median(walls)), float(r.t[-1]), r.rhs_evaluations, status=r.status,
                        final_speed=float(mr.forward_speed(r.v[-1])))
                cruise_row(out)
                user_runs(out)
        finally:
            del os.environ["BIKE_PIN_BACKEND"]
    out["notes"]["runs"] = ("wall_s of a simulate row: the integration (SimulationResult.wall_time_s); api and "
                            "cruise: the whole scenarios.run call, warm (wall_time_s of its summary: model, design, "
                            "integration, summary); cli: a whole `python -m bike_pin simulate propulsion --json` "
                            "process, start-up included; cruise: real-time factor over the simulated time reached")


def cruise_row(out: dict) -> None:
    """``cruise`` for 120 s on the road on the compiled loop: one segment per gait cycle, its gain designed at
    each cycle's speed (the steady test made strict so that the run goes on to the end); a warm call."""
    from bike_pin.scenarios import run

    kw = dict(resistance="road", duration=120.0, steady_tol=1e-9)
    run("cruise", "seed", **kw)  # warm
    walls, rows = [], []
    for _ in range(RUN_REPEATS):
        r, s = run("cruise", "seed", **kw)
        assert r.meta.get("loop") == "compiled", r.meta
        walls.append(s["wall_time_s"])
        rows.append((r, s))
    k = int(np.argsort(walls)[len(walls) // 2])
    r, s = rows[k]
    out["simulate"]["cruise 120 s compiled loop"] = _row(walls[k], float(r.t[-1]), r.rhs_evaluations,
                                                         status=r.status, simulated_s=float(r.t[-1]),
                                                         timing=s["timing"], steady_speed=s.get("steady_speed"))


def user_runs(out: dict) -> None:
    """The run as a user starts it: a warm API call, a whole command-line process (design cache warm and off)."""
    from bike_pin.scenarios import run

    run("propulsion", "seed")  # warm
    walls, outer, parts, cpus = [], [], [], []
    for _ in range(RUN_REPEATS):
        t0, c0 = time.perf_counter(), time.process_time()
        r, s = run("propulsion", "seed")
        cpus.append(time.process_time() - c0)
        outer.append(time.perf_counter() - t0)
        walls.append(s["wall_time_s"])
        parts.append(s["timing"])
    k = int(np.argsort(walls)[len(walls) // 2])
    # cpu_s: the process's CPU time for the call, a figure the other work on a shared machine changes less
    out["simulate"]["api propulsion 20 s"] = _row(walls[k], 20.0, r.rhs_evaluations, call_s=outer[k],
                                                  cpu_s=float(np.median(cpus)), timing=parts[k],
                                                  final_speed=s["final_speed"])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    # a process compiles every module it imports whose bytecode cache is missing (tenths of a second for
    # a run's hundred modules): a user's installation has them, so the processes run as a user's shell runs
    # them (without PYTHONDONTWRITEBYTECODE) after one warm-up run that writes the caches; the rows say so
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    subprocess.run([sys.executable, "-m", "bike_pin", "simulate", "propulsion", "--json"], capture_output=True,
                   env=env, cwd=ROOT, check=True)
    bytecode = {"bytecode_cache": (ROOT / "bike_pin" / "__pycache__").is_dir(),
                "dont_write_bytecode": bool(env.get("PYTHONDONTWRITEBYTECODE"))}
    for label, extra in (("cli propulsion 20 s", {}),
                         ("cli propulsion 20 s, design cache off", {"BIKE_PIN_DESIGN_CACHE": "0"})):
        walls, summaries, cpus = [], [], []
        for _ in range(RUN_REPEATS + (1 if not extra else 0)):  # the first fills the design cache
            t0, c0 = time.perf_counter(), _children_cpu()
            p = subprocess.run([sys.executable, "-m", "bike_pin", "simulate", "propulsion", "--json"],
                               capture_output=True, text=True, env={**env, **extra}, cwd=ROOT)
            walls.append(time.perf_counter() - t0)
            cpus.append(_children_cpu() - c0)
            if p.returncode != 0:
                raise RuntimeError(f"{label}: exit {p.returncode}: {p.stderr[-500:]}")
            summaries.append(json.loads(p.stdout))
        if not extra:
            walls, summaries, cpus = walls[1:], summaries[1:], cpus[1:]
        k = int(np.argsort(walls)[len(walls) // 2])
        s = summaries[k]
        # cpu_s: the process's CPU time (user + system), which the other work on a shared machine changes less
        out["simulate"][label] = _row(walls[k], 20.0, s["rhs_evaluations"], summary_wall_time_s=s["wall_time_s"],
                                      cpu_s=float(np.median(cpus)), timing=s.get("timing"),
                                      final_speed=s["final_speed"], **bytecode)
    walls, cpus = [], []
    for _ in range(RUN_REPEATS):
        t0, c0 = time.perf_counter(), _children_cpu()
        subprocess.run([sys.executable, "-m", "bike_pin", "--help"], capture_output=True, env=env, cwd=ROOT,
                       check=True)
        walls.append(time.perf_counter() - t0)
        cpus.append(_children_cpu() - c0)
    out["simulate"]["cli --help"] = {"wall_s": float(np.median(walls)), "rhs_evaluations": 0,
                                     "realtime_factor": float("nan"), "cpu_s": float(np.median(cpus)), **bytecode}


def bench_sweep_441(workers: int = 2) -> dict:
    """The 441-point gait map of 20 s propulsion runs on ``workers`` workers: wall of the whole sweep call."""
    import tempfile

    from bike_pin.studies import sweep

    load0 = os.getloadavg()
    order: dict[str, list] = {}  # each worker's points' own times, in the order it ran them

    def on_result(row):
        order.setdefault(row["worker"], []).append(float(row["wall_s"]))

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        table = sweep("propulsion", ["seed"], grid=SWEEP_441_GRID, fixed={"duration": 20.0, "switch_time": 12.0},
                      out=d, workers=workers, on_result=on_result)
        wall = time.perf_counter() - t0
    if table.attrs["summary"]["computed"] != len(table):
        raise RuntimeError(f"sweep 441 points: {table.attrs['summary']}")
    first = [w[0] for w in order.values()]
    later = [float(np.median(w[1:])) for w in order.values() if len(w) > 1]
    return {"points": int(len(table)), "workers": workers, "duration_s": 20.0, "switch_time_s": 12.0,
            "wall_s": wall, "points_per_s": len(table) / wall, "work_s": float(table["wall_s"].sum()),
            "first_point_s": first, "later_point_median_s": later,
            "statuses": {k: int(v) for k, v in table["status"].value_counts().items()},
            "load_average_before": list(load0), "load_average_after": list(os.getloadavg())}


def bench_cruise_441(workers: int = 2) -> dict:
    """The 441-point steady-speed map of ``docs/steady_gaits.md``'s seed on ``road`` without limits (21 x 21 over
    its amplitude x frequency ranges; every run goes on until it is steady or at its 150 s): wall of the sweep."""
    import tempfile

    from bike_pin.studies import sweep
    from bike_pin.studies.steady_gaits import AMPLITUDE, DURATION, FREQUENCY, ROAD, UNLIMITED

    grid = {"amplitude": [float(a) for a in np.linspace(*AMPLITUDE, 21)],
            "frequency": [float(f) for f in np.linspace(*FREQUENCY, 21)]}
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        table = sweep("cruise", ["seed"], grid=grid, fixed={"resistance": ROAD, "duration": DURATION, **UNLIMITED},
                      out=d, workers=workers)
        wall = time.perf_counter() - t0
    if table.attrs["summary"]["computed"] != len(table):
        raise RuntimeError(f"cruise 441 points: {table.attrs['summary']}")
    return {"points": int(len(table)), "workers": workers, "max_duration_s": DURATION,
            "amplitude": list(AMPLITUDE), "frequency": list(FREQUENCY), "resistance": ROAD, "limits": "off",
            "wall_s": wall, "points_per_s": len(table) / wall, "work_s": float(table["wall_s"].sum()),
            "simulated_s": float(table["t_end"].sum()), "steady": int(table["steady"].sum()),
            "statuses": {k: int(v) for k, v in table["status"].value_counts().items()},
            "load_average_before": list(load0), "load_average_after": list(os.getloadavg())}
