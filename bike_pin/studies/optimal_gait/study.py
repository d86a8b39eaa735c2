"""The whole study: warm start from the best sinusoid, solve, prove by simulation (:func:`optimize_propulsion`)."""
from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...scenarios.resistance import scenario_model
from ...util.jsonable import to_jsonable
from .friction import friction_needs, trajectory_contact, utilization
from .nlp import WARM_START_OPTIONS, SolverStats, check_every, end_speed_min, solve_ocp
from .proof import handover_contact_function, replay
from .settings import OptimizeError, OptimizeSettings
from .transcription import Trajectory, dynamics_functions, trajectory_from_run
from .warm_start import best_sinusoid, fastest, run_sinusoid


@dataclass
class OptimalGait:
    """Everything :func:`optimize_propulsion` computed.

    Attributes
    ----------
    settings : OptimizeSettings
    trajectory : Trajectory
        The optimum.
    warm_start : Trajectory
    stats : SolverStats
    optimal_speed : float
        ``V(T)`` of the optimum [m/s].
    v_min : float
        The least speed at T [m/s] (:func:`~bike_pin.studies.optimal_gait.nlp.end_speed_min`).
    replay : SimulationResult or None
        The simulated optimum (tracking, then io-phi-rho); None when it could not run (proof status
        :data:`REPLAY_FAILED`, the reason in ``replay_summary["message"]``).
    replay_summary : dict
    resistance : dict
        The resistance the NLP, the sinusoids and the replay ran on (the values of
        :class:`bike_pin.params.Resistance`, and ``set``: the ``resistance`` setting or ``params``).
    nlp_friction : dict
        The friction the optimum needs at its start and collocation points
        (:func:`~bike_pin.studies.optimal_gait.friction.friction_needs`), and ``points_over_friction``:
        the number of those points whose utilization exceeds ``settings.friction`` (0 without one),
        ``handover_utilization``: at T under io-phi-rho's torque; with a friction limit,
        ``friction_points``: ``per_gap`` (``settings.friction_points``), ``points``,
        ``points_over_friction``, ``peak_utilization`` and ``min_normal_force`` at the start and every
        point the NLP constrains (the collocation points and those between them).
    coarse_stats, coarse_speed : SolverStats, float or None
        The first, coarse solve's outcome and ``V(T)`` [m/s] (``settings.coarse_nodes``; None without).
    sinusoid : dict or None
        The best stabilized (or the given) sinusoid's summary
        (:func:`best_sinusoid`); ``sinusoid_rows`` every row of the sweep,
        ``sinusoid_sweep`` its summary, ``warm_start_source`` the gait the
        warm start ran.
    """

    params: str
    settings: OptimizeSettings
    trajectory: Trajectory
    warm_start: Trajectory
    stats: SolverStats
    optimal_speed: float
    v_min: float
    replay: object
    replay_summary: dict
    sinusoid: dict | None
    sinusoid_rows: list[dict]
    sinusoid_run: object = None
    sinusoid_sweep: dict | None = None
    warm_start_source: dict | None = None
    warm_start_run: object = None
    resistance: dict | None = None
    nlp_friction: dict | None = None
    coarse_stats: SolverStats | None = None
    coarse_speed: float | None = None

    def sinusoid_friction(self) -> dict | None:
        """The friction the compared sinusoid needs until T (:func:`friction_needs`), None without one."""
        if self.sinusoid_run is None:
            return None
        return friction_needs(self.sinusoid_run.t, self.sinusoid_run.contact_forces, self.settings.friction,
                              until=self.settings.duration)

    def summary(self) -> dict:
        """JSON-ready summary (the CLI's keys first)."""
        rs = self.replay_summary
        out = {"solver_status": self.stats.status, "iterations": self.stats.iterations,
               "wall_s": self.stats.wall_s, "optimal_speed": self.optimal_speed,
               "solver_success": bool(self.stats.success), "proof_status": rs["status"],
               "simulated_speed": rs["simulated_speed"], "tracking_error_max": rs["tracking_error_max"],
               "peak_tau_delta": rs["peak_tau_delta"], "peak_tau_rho": rs["peak_tau_rho"]}
        cs = self.coarse_stats
        out["coarse_solve"] = None if cs is None else {
            "nodes": self.settings.coarse_nodes, "solver_status": cs.status, "solver_success": cs.success,
            "iterations": cs.iterations, "wall_s": cs.wall_s, "optimal_speed": self.coarse_speed}
        out.update({"friction": self.settings.friction, "nlp_friction": self.nlp_friction,
                    "simulated_friction": rs.get("friction"), "simulated_friction_run": rs.get("friction_run"),
                    "resistance": self.resistance})
        if self.sinusoid_rows:
            # a comparison ran; None when no sinusoid of the sweep ends stabilized
            best = self.sinusoid["speed_at_T"] if self.sinusoid is not None else None
            out["best_sinusoid_speed"] = best
            out["margin_over_sinusoid"] = None if best is None else self.optimal_speed - best
        out.update({"params": self.params, "settings": self.settings.to_dict(), "solver_success": self.stats.success,
                    "objective": self.stats.objective, "max_constraint_violation": self.stats.max_violation,
                    "end_speed_min": self.v_min, "replay": rs,
                    "optimal_peak_tau": np.max(np.abs(self.trajectory.U), axis=0).tolist(),
                    "best_sinusoid": self.sinusoid, "best_sinusoid_friction": self.sinusoid_friction(),
                    "sinusoid_sweep": self.sinusoid_sweep,
                    "fastest_finished_sinusoid": fastest(self.sinusoid_rows, stabilized=False),
                    "warm_start_source": self.warm_start_source, "sinusoids_tried": self.sinusoid_rows})
        return out

    def save(self, out_dir) -> dict[str, str]:
        """Write ``optimal_run.npz`` (the replay: ``bike-pin view``), ``trajectory.npz``, ``summary.json``."""
        from ...util.files import atomic_write

        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        paths = {"trajectory": str(d / "trajectory.npz"), "summary": str(d / "summary.json")}
        if self.replay is not None:
            paths["run"] = str(d / "optimal_run.npz")
            self.replay.save(paths["run"])
        tr = self.trajectory

        def w_npz(f):
            np.savez(f, t_nodes=tr.t_nodes, y_nodes=tr.y_nodes, U=tr.U, t_points=tr.t_points(), Y=tr.Y, y0=tr.y0,
                     warm_U=self.warm_start.U, warm_Y=self.warm_start.Y, duration=tr.duration, degree=tr.degree)

        atomic_write(paths["trajectory"], w_npz)
        if self.sinusoid_run is not None:
            paths["sinusoid_run"] = str(d / "sinusoid_run.npz")
            self.sinusoid_run.save(paths["sinusoid_run"])
        text = json.dumps(to_jsonable(self.summary(), nonfinite="none"), indent=2)
        atomic_write(paths["summary"], lambda f: f.write(text.encode()))
        return paths


def optimize_propulsion(params="seed", settings: OptimizeSettings | None = None, *, gait: dict | None = None,
                        search: bool = False, grid: dict | None = None, sweep_dir=None,
                        workers: int | None = None, functions=None,
                        log: Callable[[str], None] | None = None, every: int = 10) -> OptimalGait:
    """The optimal steering gait from the propulsion scenario's initial state.

    Parameters
    ----------
    params : str or BicycleParams
    settings : OptimizeSettings, optional
    gait : dict, optional
        Sinusoid settings (keys of :data:`GAIT_KEYS`) for the warm start and
        the comparison (a one-point sweep); default the seed's gait (scenario defaults).
    search : bool
        Warm-start from and compare with the best stabilized sinusoid of a
        gait-map sweep (:func:`best_sinusoid` over ``grid``, default
        :data:`SEARCH_GRID`) instead of ``gait``.
    sweep_dir : path, optional
        Sweep directory to resume and reuse (:func:`search_sinusoids`).
    workers : int, optional
        Dask workers of the sweep (default one per core; 0: in this process).
    functions : object, optional
        CasADi dynamics (default :func:`dynamics_functions`).
    log : callable ``(str) -> None``, optional
        Progress lines (one per ``every`` IPOPT iterations).

    Notes
    -----
    The warm start is the best stabilized sinusoid's run.  If no sinusoid
    ends stabilized within the limits, it is the fastest that reaches T
    (finished, not stabilized: no ``best_sinusoid_speed`` then), else the
    given (or the seed's) gait run without limits, its torques clipped.
    """
    settings = OptimizeSettings() if settings is None else settings
    every = check_every(every)
    # the model with the settings' resistance, as a scenario builds it (the sinusoids run on its parameter set)
    model = scenario_model(params if params is not None else "seed", settings.run_options())
    fns = dynamics_functions(model) if functions is None else functions
    emit = log if log is not None else (lambda s: None)
    limits = settings.torque_limits
    T = settings.duration
    gait = {} if (gait is None and not search) else gait
    given = None if search else gait
    v_min = end_speed_min(model, settings)  # before any work: fails on a model without a critical speed
    sin_res, sin_s, rows = best_sinusoid(model.params, T, limits, gait=given, grid=grid, progress=emit,
                                         sweep_dir=sweep_dir, workers=workers)
    if sin_res is not None:
        warm_run = sin_res
        warm_src = {"gait": sin_s["gait"], "stabilized": True, "limits": True}
        emit(f"warm start: sinusoid {sin_s['gait']} V(T) = {sin_s['speed_at_T']:.4f} m/s (best stabilized)")
    else:
        reach = fastest(rows, stabilized=False)
        if reach is not None:
            warm_run, ws = run_sinusoid(model.params, reach["settings"], T, limits)
            ws.update(gait=reach["gait"], sweep_key=reach["key"], sweep_speed_at_T=reach["speed_at_T"],
                      stabilized=False)
            warm_src = {"gait": reach["gait"], "stabilized": False, "limits": True, "summary": ws}
            emit(f"no sinusoid of the sweep ends stabilized within the limits; warm start from the fastest that "
                 f"reaches T: {reach['gait']} V(T) = {reach['speed_at_T']:.4f} m/s")
        else:
            warm_run, _ = run_sinusoid(model.params, given or {}, T)
            warm_src = {"gait": dict(given or {}), "stabilized": False, "limits": False}
            emit("no sinusoid of the sweep finishes within the limits; warm start from the gait without limits, "
                 "its torques clipped")

    def prog(it, f, viol, wall):
        emit(f"ipopt iteration {it:5d}: objective {f:+.6f}, max violation {viol:.2e}, {wall:7.1f} s")

    coarse_stats = coarse_speed = None
    fine_opts = None
    nc = settings.coarse_nodes
    if nc:
        # a first solve on the coarse mesh from the sinusoid; its optimum starts the solve on settings.nodes
        cwarm = trajectory_from_run(model, warm_run, T, nc, limits * settings.headroom)
        ctraj, coarse_stats = solve_ocp(model, settings.replace(nodes=nc, coarse_nodes=0), cwarm, fns, v_min=v_min,
                                        progress=prog, every=every)
        coarse_speed = model.forward_speed(ctraj.Y[-1, model.nq:])
        emit(f"ipopt, coarse solve on {nc} intervals: {coarse_stats.status} after {coarse_stats.iterations} "
             f"iterations, {coarse_stats.wall_s:.1f} s, V(T) = {coarse_speed:.4f} m/s")
        if coarse_stats.success:
            warm, fine_opts = ctraj.resample(settings.nodes), WARM_START_OPTIONS
    if fine_opts is None:
        warm = trajectory_from_run(model, warm_run, T, settings.nodes, limits * settings.headroom)
    traj, stats = solve_ocp(model, settings, warm, fns, v_min=v_min, progress=prog, every=every,
                            ipopt_options=fine_opts)
    emit(f"ipopt: {stats.status} after {stats.iterations} iterations, {stats.wall_s:.1f} s")
    opt_speed = model.forward_speed(traj.Y[-1, model.nq:])
    tc, cc = trajectory_contact(model, traj, fns)
    nlp_friction = friction_needs(tc, cc, settings.friction)
    mu = settings.friction
    nlp_friction["points_over_friction"] = 0 if mu is None else int(np.sum(np.any(utilization(cc) > mu, axis=1)))
    nlp_friction["points"] = int(len(tc))
    if mu is not None:
        # at every point the NLP constrains: the collocation points and those between (settings.friction_points)
        tf, cf = trajectory_contact(model, traj, fns, settings.friction_points)
        uf = utilization(cf)
        nlp_friction["friction_points"] = {
            "per_gap": settings.friction_points, "points": int(len(tf)),
            "points_over_friction": int(np.sum(np.any(uf > mu, axis=1))),
            "peak_utilization": {w: float(np.max(uf[:, i])) for i, w in enumerate(("rear", "front"))},
            "min_normal_force": {w: float(np.min(cf[:, 0, i])) for i, w in enumerate(("rear", "front"))}}
    # at T under io-phi-rho's torque (the handover; constrained with a friction limit too)
    ch = np.asarray(handover_contact_function(model, settings, fns)(traj.Y[-1])).reshape(1, 3, 2)
    nlp_friction["handover_utilization"] = dict(zip(("rear", "front"), map(float, utilization(ch)[0])))
    emit(f"optimum: peak friction utilization {_pair(nlp_friction['peak_utilization'])}, least normal force "
         f"{_pair(nlp_friction['min_normal_force'], '.1f')} N (rear, front)")
    try:
        rep, rs = replay(model, traj, settings, fns)
    except OptimizeError as exc:
        # the proof could not run (no tracking gains, or the run left the model's domain): it did not finish
        rep, rs = None, failed_replay(str(exc))
        emit(f"replay: {rs['status']}: {exc}")
    else:
        emit(f"replay: {rs['status']}, simulated V(T) = {rs['simulated_speed']}, optimizer {opt_speed:.4f} m/s; "
             f"peak friction utilization {_pair(rs['friction_run']['peak_utilization'])} (rear, front)")
    res_used = {"set": settings.resistance if settings.resistance is not None else "params",
                **model.params.resistance.to_dict()}
    return OptimalGait(params=model.params.name, settings=settings, trajectory=traj, warm_start=warm, stats=stats,
                       optimal_speed=opt_speed, v_min=v_min, replay=rep, replay_summary=rs, sinusoid=sin_s,
                       sinusoid_rows=list(rows), sinusoid_run=sin_res, sinusoid_sweep=dict(rows.sweep),
                       warm_start_source=warm_src, warm_start_run=warm_run, resistance=res_used,
                       nlp_friction=nlp_friction, coarse_stats=coarse_stats, coarse_speed=coarse_speed)


#: The proof's status when the replay could not be simulated (:func:`failed_replay`).
REPLAY_FAILED = "replay_failed"


def failed_replay(message: str) -> dict:
    """The replay summary of a proof that could not run: status :data:`REPLAY_FAILED`, no numbers."""
    return {"status": REPLAY_FAILED, "success": False, "message": message, "simulated_speed": None,
            "final_speed": None, "tracking_error_max": None, "peak_tau_delta": None, "peak_tau_rho": None,
            "work": None, "friction": None, "friction_run": None}


def _pair(d: dict, fmt: str = ".3f") -> str:
    return ", ".join(format(x, fmt) for x in d.values())


__all__ = ["REPLAY_FAILED", "OptimalGait", "failed_replay", "optimize_propulsion"]
