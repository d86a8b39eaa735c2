"""The optimal periodic gait, the whole study: best sinusoid, optimum, proof by simulation (:func:`optimize_cruise`).

1. The warm start: straight upright rolling at the speed, the steer a sinusoid
   (:func:`~bike_pin.studies.optimal_gait.periodic.guess_period`), on ``coarse_nodes`` intervals.
2. The best sinusoid: the periodic NLP with the steer restricted to ``a sin(2 pi t / T + phase)``
   (:func:`~bike_pin.studies.optimal_gait.periodic.solve_periodic` with ``sinusoid=True``): same
   model, resistance, limits and friction, so the comparison is like for like; solved on the coarse
   mesh, then on the fine one from the coarse optimum
   (:func:`~bike_pin.studies.optimal_gait.periodic.resample_period`; should that not converge, once
   more from the coarse optimum with :data:`WARM_START_IPOPT`).
3. The optimum: the same NLP without the restriction on the fine mesh, warm-started from the best
   sinusoid (a feasible point of it, so the optimum's power is at most the sinusoid's).
4. The proof: :func:`~bike_pin.studies.optimal_gait.periodic_proof.replay_periodic`.
"""
from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...analysis.energetics import input_energetics
from ...scenarios import RunOptions
from ...scenarios.resistance import scenario_model
from ...util.jsonable import to_jsonable
from .cruise_settings import CruiseSettings
from .nlp import WARM_START_OPTIONS
from .periodic import CONTACT_ROWS, PeriodicGait, guess_period, resample_period, solve_periodic, steer_harmonics
from .periodic_proof import replay_periodic
from .settings import OptimizeError
from .transcription import dynamics_functions

#: Keys of the ``--json`` summary that ``bike-pin optimize cruise`` promises (issue 19), in order.
CRUISE_JSON_KEYS = ("solver_status", "iterations", "wall_s", "period", "mean_speed", "mean_positive_power",
                    "cost_of_transport", "simulated_mean_speed", "simulated_mean_power", "best_sinusoid")


def gait_figures(model, gait: PeriodicGait) -> dict:
    """What a periodic gait does: speed, powers, cost of transport, harmonics, lean use, friction needed."""
    tr = gait.trajectory
    T = tr.duration
    t = np.linspace(0.0, T, 2001)
    Y = np.array([tr.y(s) for s in t])
    U = np.array([tr.u(s) for s in t])
    iw = [model.nq + model.v_names.index(n) for n in model.tau_names]
    P = U * Y[:, iw]
    net = float(np.trapezoid(P.sum(axis=1), t) / T)
    en = input_energetics(t, U, Y[:, iw], model.tau_names)
    pos_in = [en[n]["positive_work"] / T for n in model.tau_names]
    mg = model.params.total_mass * model.params.gravity
    cf = gait.contact
    util, normal = {}, {}
    for wheel, (n_, lo_, la_) in CONTACT_ROWS.items():
        util[wheel] = float(np.max(np.hypot(cf[:, lo_], cf[:, la_]) / cf[:, n_]))
        normal[wheel] = float(np.min(cf[:, n_]))
    amp = {n: float(0.5 * (Y[:, model.idx[n]].max() - Y[:, model.idx[n]].min())) for n in ("phi_r", "delta", "rho")}
    return {"period": T, "frequency": 1.0 / T, "mean_speed": gait.speed, "mean_positive_power": gait.power,
            "nlp_mean_positive_power": gait.nlp_power,
            "mean_input_power": net, "cost_of_transport": net / (mg * gait.speed) if gait.speed > 0 else None,
            "positive_cost_of_transport": gait.power / (mg * gait.speed) if gait.speed > 0 else None,
            "positive_power_per_input": dict(zip(model.tau_names, pos_in)),
            "negative_power_per_input": {n: en[n]["negative_work"] / T for n in model.tau_names},
            "metabolic_power": en["total"]["metabolic_power"],
            "peak_power": {n: en[n]["peak_power"] for n in model.tau_names},
            "peak_tau": dict(zip(model.tau_names, np.max(np.abs(tr.U), axis=0).tolist())),
            "peak_rate": {n: float(np.max(np.abs(Y[:, model.nq + model.v_names.index(n)]))) for n in model.tau_names},
            "half_range": amp, "steer_harmonics": steer_harmonics(gait, model),
            "friction_needed": util, "min_normal_force": normal,
            "periodicity_residual": gait.periodicity_residual,
            "solver_status": gait.stats.status, "solver_success": gait.stats.success,
            "iterations": gait.stats.iterations, "wall_s": gait.stats.wall_s,
            "max_constraint_violation": gait.stats.max_violation}


@dataclass
class OptimalCruise:
    """Everything :func:`optimize_cruise` computed (the optimum, the best sinusoid, the proof)."""

    params: str
    settings: CruiseSettings
    optimum: PeriodicGait
    sinusoid: PeriodicGait | None
    figures: dict
    sinusoid_figures: dict | None
    replay: object
    replay_summary: dict | None

    @property
    def solver_success(self) -> bool:
        return bool(self.optimum.stats.success)

    @property
    def proof_holds(self) -> bool:
        return bool(self.replay_summary is not None and self.replay_summary["holds"])

    def summary(self) -> dict:
        """JSON-ready summary (:data:`CRUISE_JSON_KEYS` first)."""
        f, rs = self.figures, self.replay_summary or {}
        best = None
        if self.sinusoid_figures is not None:
            sf = self.sinusoid_figures
            best = {k: sf[k] for k in (
                "solver_status", "solver_success", "period", "frequency", "mean_speed", "mean_positive_power",
                "mean_input_power", "cost_of_transport", "metabolic_power", "positive_power_per_input",
                "negative_power_per_input", "peak_tau", "half_range", "steer_harmonics", "friction_needed")}
            best.update(amplitude=self.sinusoid.amplitude, phase=self.sinusoid.phase,
                        sinusoid_deviation=self.sinusoid.sinusoid_deviation)
            # a comparison only between two converged solves (else None: the statuses say why)
            ok = bool(sf["solver_success"] and f["solver_success"])
            if self.settings.problem == "speed":
                best["power_saved"] = sf["mean_positive_power"] - f["mean_positive_power"] if ok else None
                best["power_saved_fraction"] = best["power_saved"] / sf["mean_positive_power"] if ok else None
            else:
                best["speed_gained"] = f["mean_speed"] - sf["mean_speed"] if ok else None
        out = {"solver_status": f["solver_status"], "iterations": f["iterations"], "wall_s": f["wall_s"],
               "period": f["period"], "mean_speed": f["mean_speed"], "mean_positive_power": f["mean_positive_power"],
               "cost_of_transport": f["cost_of_transport"],
               "simulated_mean_speed": rs.get("simulated_mean_speed"),
               "simulated_mean_power": rs.get("simulated_mean_power"), "best_sinusoid": best,
               "solver_success": self.solver_success, "proof_holds": self.proof_holds,
               "proof_status": rs.get("status"), "problem": self.settings.problem, "params": self.params,
               "resistance": self.settings.resistance, "optimum": f, "proof": rs,
               "settings": self.settings.to_dict()}
        return out

    def save(self, out_dir) -> dict[str, str]:
        """Write ``cruise_run.npz`` (the proof's run: ``bike-pin view``), ``period.npz`` and ``summary.json``."""
        from ...util.files import atomic_write

        d = Path(out_dir)
        d.mkdir(parents=True, exist_ok=True)
        paths = {"summary": str(d / "summary.json"), "period": str(d / "period.npz")}
        if self.replay is not None:
            paths["run"] = str(d / "cruise_run.npz")
            self.replay.save(paths["run"])
        tr = self.optimum.trajectory

        def w_npz(fh):
            np.savez(fh, t_nodes=tr.t_nodes, y_nodes=tr.y_nodes, U=tr.U, t_points=tr.t_points(), Y=tr.Y, y0=tr.y0,
                     period=tr.duration, degree=tr.degree)

        atomic_write(paths["period"], w_npz)
        text = json.dumps(to_jsonable(self.summary(), nonfinite="none"), indent=2)
        atomic_write(paths["summary"], lambda fh: fh.write(text.encode()))
        return paths


def cruise_model(params, settings: CruiseSettings):
    """The model of ``params`` with the settings' resistance (the scenarios' resistance layer)."""
    try:
        opts = RunOptions(resistance=settings.resistance)
    except Exception as exc:  # the options layer's one-line error, as an optimizer error
        raise OptimizeError(str(exc)) from None
    model = scenario_model(params if params is not None else "seed", opts)
    if not model.has_rider:
        raise OptimizeError(f"optimize cruise needs a leaning rider (two inputs); params {model.params.name!r} "
                            "have no lean hinge")
    return model


def _coarse(settings: CruiseSettings) -> int:
    c = settings.coarse_nodes
    return c if 0 < c < settings.nodes else settings.nodes


#: IPOPT options of the second fine solve from the coarse optimum, when the first (default options) did
#: not converge: the barrier starts small and decreases monotonically (the coarse optimum is near the
#: fine one; the adaptive barrier may first move away from it).  The 40-interval best sinusoid at
#: 1.45 m/s of ``docs/steady_gaits.md`` reaches ``max_iter`` = 1000 with the defaults and converges with
#: these (:data:`~bike_pin.studies.optimal_gait.nlp.WARM_START_OPTIONS` of the propulsion optimum,
#: without the ``ipopt.`` prefix).  Not the first choice: the periodic NLP has several local optima in
#: the period, and from the same start the two strategies may end in different ones.
WARM_START_IPOPT = {k.removeprefix("ipopt."): v for k, v in WARM_START_OPTIONS.items()}


def _solve(model, settings: CruiseSettings, warm, fns, sinusoid: bool, what: str, emit) -> PeriodicGait:
    """One problem: on the coarse mesh from ``warm`` (if any), then on the fine one from its optimum."""
    nc = _coarse(settings)
    from_coarse = False
    if warm.N != settings.nodes and nc != settings.nodes:
        g = solve_periodic(model, settings.replace(nodes=nc), warm if warm.N == nc else resample_period(warm, nc),
                           fns, sinusoid=sinusoid)
        emit(f"{what}, {nc} nodes: {g.stats.status} after {g.stats.iterations} iterations ({g.stats.wall_s:.1f} s): "
             f"T = {g.period:.4f} s, V = {g.speed:.4f} m/s, P+ = {g.power:.4f} W")
        from_coarse = g.stats.success
        warm = g.trajectory if from_coarse else warm
    if warm.N != settings.nodes:
        warm = resample_period(warm, settings.nodes)
    g = solve_periodic(model, settings, warm, fns, sinusoid=sinusoid)
    _fine_emit(emit, what, settings, g)
    if from_coarse and not g.stats.success:
        first = g.stats
        g = solve_periodic(model, settings, warm, fns, sinusoid=sinusoid, ipopt_options=WARM_START_IPOPT)
        _fine_emit(emit, f"{what} (again from the coarse optimum, barrier started at {WARM_START_IPOPT['mu_init']:g})",
                   settings, g)
        # the cost of the solution is that of both solves
        g = dataclasses.replace(g, stats=dataclasses.replace(g.stats, iterations=first.iterations + g.stats.iterations,
                                                             wall_s=first.wall_s + g.stats.wall_s))
    return g


def _fine_emit(emit, what: str, settings: CruiseSettings, g: PeriodicGait) -> None:
    emit(f"{what}, {settings.nodes} nodes: {g.stats.status} after {g.stats.iterations} iterations "
         f"({g.stats.wall_s:.1f} s): T = {g.period:.4f} s, V = {g.speed:.4f} m/s, P+ = {g.power:.4f} W "
         f"(NLP quadrature {g.nlp_power:.4f} W)")


def optimize_cruise(params="seed", settings: CruiseSettings | None = None, *, functions=None,
                    sinusoid: bool = True, proof: bool = True,
                    log: Callable[[str], None] | None = None) -> OptimalCruise:
    """The optimal periodic gait of ``settings`` (module docstring), its best sinusoid and its proof.

    Parameters
    ----------
    params : str or BicycleParams
    settings : CruiseSettings
        ``speed`` or ``max_power`` given (:class:`CruiseSettings`).
    functions : CasadiFunctions, optional
        Of the model with the settings' resistance (default: built).
    sinusoid : bool
        Solve the sinusoid-restricted problem first (the comparison and the warm start).
    proof : bool
        Run the proof by simulation (when IPOPT converged).
    log : callable ``(str) -> None``, optional
    """
    if settings is None:
        raise OptimizeError("optimize cruise needs settings with speed or max_power")
    emit = log if log is not None else (lambda s: None)
    model = cruise_model(params, settings)
    fns = dynamics_functions(model) if functions is None else functions
    warm = guess_period(model, settings.replace(nodes=_coarse(settings)))
    sin = None
    if sinusoid:
        sin = _solve(model, settings, warm, fns, True, "best sinusoid", emit)
        warm = sin.trajectory if sin.stats.success else warm
    opt = _solve(model, settings, warm, fns, False, "optimum", emit)
    rep, rs = None, None
    if proof and opt.stats.success:
        emit(f"proof: {settings.periods} periods tracked by the periodic TV-LQR")
        rep, rs = replay_periodic(model, opt, settings, fns)
        emit(f"proof: {rs['status']}, {'holds' if rs['holds'] else 'fails'}: simulated V = "
             f"{rs['simulated_mean_speed']}, P+ = {rs['simulated_mean_power']}")
    return OptimalCruise(params=model.params.name, settings=settings, optimum=opt, sinusoid=sin,
                         figures=gait_figures(model, opt),
                         sinusoid_figures=gait_figures(model, sin) if sin is not None else None,
                         replay=rep, replay_summary=rs)


__all__ = ["CRUISE_JSON_KEYS", "OptimalCruise", "cruise_model", "gait_figures", "optimize_cruise"]
