"""``benchmarks/results.json`` and the README's performance table (between ``perf:start`` and ``perf:end``)."""
from __future__ import annotations

import json
import math
from pathlib import Path

from timing import N_AGREEMENT, N_BLOCKS, N_CALLS, machine

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
#: The results file, the one source of the README's table.
RESULTS = HERE / "results.json"


def load_results() -> dict:
    """The results of the last runs (``{}`` without a results file)."""
    return json.loads(RESULTS.read_text()) if RESULTS.exists() else {}


def write_results(res: dict) -> None:
    """Write ``res`` as ``results.json``."""
    RESULTS.write_text(json.dumps(res, indent=2) + "\n")


def add_entry(name: str, bench, readme: bool = True) -> int:
    """Add (or replace) one entry ``name = bench()`` of results.json, keep the rest, refresh the README table."""
    from timing import load

    res = load_results() if RESULTS.exists() else {"machine": machine()}
    before = load()
    res[name] = bench()
    if isinstance(res[name], dict):
        res[name].setdefault("load_average_before", before["load_average"])
        res[name]["uptime_before"] = before["uptime"]
    write_results(res)
    if readme:
        write_readme_table(res)
    print(json.dumps(res[name], indent=1))
    return 0


def readme_table(res: dict) -> str:
    """The README's performance table (Markdown) of the results ``res``."""
    m = res["machine"]
    lines = [f"Measured by `make bench` on {m['cores']} cores, {m['processor']}, Python {m['python']}, "
             f"numpy {m['numpy']}, pin {m['pin']}, sympy {m['sympy']} (per call: the fastest of {N_BLOCKS} medians "
             f"of {N_CALLS} calls each, after warm-up; runs: median of 3; `benchmarks/results.json`, which also "
             "keeps every block's median).", "",
             "| reduced dynamics, one call | median [us] |", "|---|---|"]
    for k, v in res["rhs_us"].items():
        lines.append(f"| {k} | {v:.1f} |")
    if res.get("jacobian_us"):
        lines += ["", "| Jacobian of the right-hand side d(q_dot, v_dot)/d(q, v, tau) | median [us] |",
                  "|---|---|"]
        lines += [f"| {k} | {v:.1f} |" for k, v in res["jacobian_us"].items()]
    lines += ["", "| run | wall [s] | dynamics evaluations | real-time factor |", "|---|---|---|---|"]
    for k, v in res["simulate"].items():
        rt = v["realtime_factor"]
        rt = "—" if rt is None or (isinstance(rt, float) and math.isnan(rt)) else f"{rt:.1f}"
        lines.append(f"| {k} | {v['wall_s']:.3f} | {v['rhs_evaluations'] or '—'} | {rt} |")
    if m.get("runs_load_average") or m.get("load_average"):
        la = m.get("runs_load_average") or m.get("load_average")
        lines += ["", f"Load average (1, 5, 15 min) when the runs were measured: {', '.join(f'{x:.2f}' for x in la)} "
                      f"on {m['cores']} cores (a shared machine: other work ran beside them)."]
    def load_before(la):
        return f"; load average before {', '.join(f'{x:.2f}' for x in la)}" if la else ""

    s441 = res.get("sweep_441")
    if s441:
        la = s441.get("load_average_before")
        lines += ["", f"Gait map: {s441['points']} propulsion runs of {s441['duration_s']:g} s on "
                      f"{s441['workers']} workers (`python benchmarks/run.py --sweep-441`): {s441['wall_s']:.1f} s "
                      f"wall ({s441['points_per_s']:.1f} points/s; {s441['work_s']:.1f} s of runs), cluster start "
                      "and worker warm-up included; each worker's first point "
                      + ", ".join(f"{x:.3f}" for x in s441["first_point_s"]) + " s, its later points' median "
                      + ", ".join(f"{x:.3f}" for x in s441["later_point_median_s"]) + " s"
                      + load_before(la) + "."]
    c441 = res.get("cruise_441")
    if c441:
        la = c441.get("load_average_before")
        lines += ["", f"Steady-speed map: {c441['points']} cruise runs on `{c441['resistance']}` without limits, each "
                      f"until steady or {c441['max_duration_s']:g} s ({c441['steady']} steady; "
                      f"{c441['simulated_s']:.0f} s simulated), on {c441['workers']} workers "
                      f"(`python benchmarks/run.py --cruise-441`): {c441['wall_s']:.1f} s wall "
                      f"({c441['points_per_s']:.1f} points/s), cluster start included"
                      + load_before(la) + "."]
    sw = res.get("sweep")
    if sw:
        lines += ["", f"| sweep ({sw['points']} propulsion runs of {sw['duration_s']:g} s, "
                      f"{sw.get('backend', 'numpy')} "
                      "backend, Dask LocalCluster) | wall [s] | points/s | same points in as many plain processes "
                      "[s] | engine overhead per point [s] | overhead / work per point | the same, back to back "
                      "| engine time outside the points | against one process | cluster start + worker warm-up [s] |",
                  "|---|---|---|---|---|---|---|---|---|---|",
                  f"| one plain process, no engine | {sw['serial_s']:.1f} | {sw['points'] / sw['serial_s']:.2f} "
                  "| — | — | — | — | — | — | — |"]
        for w in sw["by_workers"].values():
            each = [x["by_workers"][str(w["workers"])]["overhead_fraction"] for x in sw.get("rounds_detail", [])]
            spread = f" ({100 * min(each):.1f} to {100 * max(each):.1f} %)" if len(each) > 1 else ""
            lines.append(f"| {w['workers']} worker(s) | {w['wall_s']:.1f} | {w['points_per_s']:.2f} | "
                         f"{w.get('plain_processes_wall_s', math.nan):.1f} | {w['overhead_per_point_s']:.3f} | "
                         f"{100 * w['overhead_fraction']:.1f} %{spread} | "
                         f"{100 * w.get('paired_overhead_fraction', math.nan):.1f} % "
                         f"| {100 * w.get('outside_points_fraction', math.nan):.1f} % "
                         f"| {100 * w.get('overhead_vs_serial_fraction', math.nan):+.1f} % | "
                         f"{w['cluster_start_s'] + w['worker_warmup_s']:.1f} |")
        ps = sw.get("point_slowdown")
        if ps:
            lines.append("")
            lines.append(f"A point's own time on a worker against the same point in a plain process, back to back "
                         f"(median of {ps['point_process']['pairs']} pairs): "
                         f"{100 * ps['point_process']['median']:+.1f} % in the worker's point process (the default), "
                         f"{100 * ps['worker_thread']['median']:+.1f} % in its task thread (`isolate=False`); "
                         + (f"on a worker with Dask's default settings (`dask worker` unless told): "
                            f"{100 * ps['point_process_dask_defaults']['median']:+.1f} % and "
                            f"{100 * ps['worker_thread_dask_defaults']['median']:+.1f} %. "
                            if "worker_thread_dask_defaults" in ps else "") +
                         f"Medians of {sw['rounds']} interleaved rounds; the one-process time varied by "
                         f"{100 * sw['serial_spread']:.0f} % between rounds. Measured by "
                         "`python benchmarks/run.py --sweep`, which may run at another time than the rest of this "
                         "table (compare its one-process time with the propulsion run above).")
    op = res.get("optimize")
    if op:
        sb = op.get("best_sinusoid_speed")
        lines += ["", f"| optimal gait ({op['horizon_s']:g} s, {op['nodes']} nodes, torque limits "
                      f"{op['max_steer_torque']:g} / {op['max_lean_torque']:g} N m; "
                      "`python benchmarks/run.py --optimize`) | IPOPT | iterations | solve wall [s] | study wall [s] "
                      "| V(T) optimizer [m/s] | V(T) simulated [m/s] | best stabilized sinusoid [m/s] |",
                  "|---|---|---|---|---|---|---|---|",
                  f"| seed | {op['solver_status']} | {op['iterations']} | {op['wall_s']:.1f} | "
                  f"{op['study_wall_s']:.1f} "
                  f"| {op['optimal_speed']:.4f} | "
                  + ("—" if op["simulated_speed"] is None else f"{op['simulated_speed']:.4f}")
                  + f" | {'none' if sb is None else format(sb, '.4f')} |"]
    if res.get("build_s"):
        lines += ["", "| build of the compiled backend | [s] |", "|---|---|"]
        lines += [f"| {k} | {v:.3g} |" for k, v in res["build_s"].items()]
    if res["agreement"]:
        ag = ", ".join(f"{k}: {v['max_rel_error']:.1e}" for k, v in res["agreement"].items()
                       if isinstance(v, dict) and not k.startswith("compiled"))
        lines += ["", f"Pinocchio vs. sympy reference, accelerations at {N_AGREEMENT} random states, largest "
                      f"relative difference: {ag}."]
        cg = ", ".join(f"{k.split('/')[-1]}: {v['max_rel_error']:.1e}" for k, v in res["agreement"].items()
                       if isinstance(v, dict) and k.startswith("compiled"))
        if cg:
            lines += ["", f"Compiled vs. numpy backend, accelerations at {N_AGREEMENT} random states, largest "
                          f"relative difference: {cg}."]
    for k, v in res.get("notes", {}).items():
        if "not built" in v or "unavailable" in v:
            lines.append(f"\nNote ({k}): {v}")
    return "\n".join(lines)


def write_readme_table(res: dict) -> None:
    """Replace the README's table between its ``perf`` markers by :func:`readme_table` of ``res``."""
    readme = ROOT / "README.md"
    if not readme.exists():
        return
    text = readme.read_text()
    a, b = "<!-- perf:start -->", "<!-- perf:end -->"
    if a in text and b in text:
        head, rest = text.split(a, 1)
        _, tail = rest.split(b, 1)
        readme.write_text(head + a + "\n" + readme_table(res) + "\n" + b + tail)
