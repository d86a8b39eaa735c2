"""docs/steady_gaits.md: the fitted exponent, the study's readings of a table, and the generator on a tiny grid."""
import math

import numpy as np
import pandas as pd
import pytest

from bike_pin.analysis.scaling import fit_power_law
from bike_pin.studies.steady_gaits import (
    SteadyGaitsOptions,
    definitions,
    fastest,
    optimal_frequencies,
    speed_at_power,
)


def test_the_fit_recovers_an_exact_power_law():
    a = np.array([0.02, 0.03, 0.05, 0.08, 0.13])
    for n in (1.0, 2.0, 2.7):
        fit = fit_power_law(a, 3.5 * a ** n)
        assert fit.exponent == pytest.approx(n, abs=1e-12)
        assert fit.prefactor == pytest.approx(3.5, rel=1e-11)
        assert fit.stderr < 1e-10 and fit.points == 5
        np.testing.assert_allclose(fit.local, n, atol=1e-12)


def test_the_fit_of_a_law_with_a_correction_tends_to_its_leading_exponent():
    """V = K a^2 (1 + c a): the local exponent is 2 + c a / (1 + c a), which the fit averages over the range."""
    c = 3.0
    a = 0.01 * 2 ** (np.arange(6) / 2)
    fit = fit_power_law(a, 2.0 * a ** 2 * (1 + c * a))
    lo, hi = 2 + c * a[0] / (1 + c * a[0]), 2 + c * a[-1] / (1 + c * a[-1])
    assert lo < fit.exponent < hi
    assert np.all(np.diff(fit.local) > 0)  # the correction shows as a rising local exponent


def test_the_fit_is_unbiased_within_its_standard_error_on_noisy_data():
    rng = np.random.default_rng(19)
    a = np.geomspace(0.02, 0.2, 8)
    errors = []
    for _ in range(200):
        fit = fit_power_law(a, 0.7 * a ** 1.5 * np.exp(rng.normal(0, 0.05, a.size)))
        errors.append((fit.exponent - 1.5) / fit.stderr)
    errors = np.array(errors)
    # a t-like statistic: mean ~ 0, spread ~ 1 (6 degrees of freedom: sd sqrt(6/4) = 1.22)
    assert abs(errors.mean()) < 0.25 and 0.8 < errors.std() < 1.6


def test_the_fit_uses_positive_points_only_and_refuses_too_few():
    fit = fit_power_law([0.1, 0.2, 0.4, 0.8], [1e-3, 4e-3, -1.0, math.nan])
    assert fit.points == 2 and fit.exponent == pytest.approx(2.0, abs=1e-12) and math.isnan(fit.stderr)
    with pytest.raises(ValueError, match="needs two points with distinct x > 0 and y > 0; got 1"):
        fit_power_law([0.1, 0.2], [1e-3, 0.0])


def _table(rows):
    return pd.DataFrame(rows)


def test_fastest_optimal_frequency_and_speed_at_power_read_the_steady_rows():
    t = _table([
        dict(amplitude=0.1, frequency=1.0, status="steady", steady_speed=0.2, mean_positive_power=5.0),
        dict(amplitude=0.1, frequency=2.0, status="steady", steady_speed=0.3, mean_positive_power=9.0),
        dict(amplitude=0.2, frequency=1.0, status="steady", steady_speed=0.5, mean_positive_power=12.0),
        dict(amplitude=0.2, frequency=2.0, status="lift_off", steady_speed=0.9, mean_positive_power=30.0),
        dict(amplitude=0.3, frequency=1.0, status="finished", steady_speed=0.8, mean_positive_power=20.0),
    ])
    b = fastest(t)
    assert (b["amplitude"], b["frequency"]) == (0.2, 1.0)  # the lift_off and unsteady rows do not count
    assert optimal_frequencies(t) == [(0.1, 2.0, 0.3), (0.2, 1.0, 0.5)]
    line = t[np.isclose(t["frequency"], 1.0)]
    assert speed_at_power(line, 8.5) == pytest.approx(0.2 + 0.3 * 3.5 / 7.0)
    assert math.isnan(speed_at_power(line, 15.0))  # beyond the steady points: no answer, not an extrapolation
    assert fastest(t[t["status"] != "steady"]) is None


def test_the_tiny_study_is_a_few_points_and_the_full_one_has_the_sections():
    small = definitions(SteadyGaitsOptions(small=True))
    full = definitions(SteadyGaitsOptions())
    assert {d["kind"] for d in full} == {"map", "scaling", "design"}
    assert sum(len(d["grid"].get("amplitude", [1])) for d in small) < sum(len(d["grid"].get("amplitude", [1]))
                                                                          for d in full)
    for d in full:
        if d["kind"] == "design":  # the seed's own value is on every design line (the fixed-power reference)
            from bike_pin.params import design_value, get_preset

            assert design_value(get_preset("seed"), d["design"]) in d["grid"][d["design"]]
    limited = [d for d in full if d["id"].endswith("_limited")]
    assert limited and all(d["fixed"]["human_limits"] == "on" for d in limited)


# ---------------------------------------------------------------------------------------------
# the page from tables: a synthetic law through the writer (fast), then the generator itself (slow)
# ---------------------------------------------------------------------------------------------
def _synthetic_tables(defs, law):
    """Tables of the study's sweeps with every cruise run steady at ``law(row)`` m/s, power ~ V."""
    tables = {}
    for d in defs:
        from bike_pin.studies.sweeps import grid_variations

        rows = []
        for i, var in enumerate(grid_variations(d["grid"])):
            r = {**d["fixed"], "amplitude": 0.4, "frequency": 1.0, **var, "key": f"{d['id']}-{i}", "message": "",
                 "wall_s": 3.0}
            v = law(r)
            r.update(status="steady", steady=True, steady_speed=v, mean_positive_power=100.0 * v,
                     mean_input_power=5.0 * v, metabolic_power=400.0 * v, cost_of_transport=0.008, cycles=40,
                     speed_at_switch=math.nan, critical_speed=math.nan, stabilized=True)
            rows.append(r)
        tables[d["id"]] = pd.DataFrame(rows)
    return tables


def test_the_page_prints_the_fit_and_the_fastest_gait_of_its_tables(tmp_path):
    from bike_pin.reports.steady_gaits import walking_power, write_page

    options = SteadyGaitsOptions(small=True)
    defs = definitions(options)
    tables = _synthetic_tables(defs, lambda r: 3.0 * r["amplitude"] ** 2 * r["frequency"]
                               * (1.0 + 0.05 * r.get("trail", 0.08)))
    rest = {"seed": dict(status="steer_runaway", speed_at_switch=0.11, io_phi_rho_critical_speed=0.58,
                         can_take_over=False)}
    text = write_page(tmp_path, defs, tables, None, options, 60.0, {"seed": 0.58}, rest)
    assert "| The seed bicycle | `steer_runaway` | 0.11 | 0.58 | no |" in text
    assert (tmp_path / "steady_gaits.md").read_text() == text
    runs = sum(len(t) for t in tables.values())
    assert f"the runs took {runs * 3.0 / 60:.1f} min of worker time" in text
    fast = tables["seed_map_free"].loc[tables["seed_map_free"]["steady_speed"].idxmax()]
    assert f"steady speed **{fast['steady_speed']:.4g} m/s**" in text
    assert f"--amplitude {fast['amplitude']:.12g} --frequency {fast['frequency']:.12g}" in text
    # walking at the same speed, by Ralston's relation (29 + 0.0053 v^2 cal/(kg min), v in m/min), by hand
    v = fast["steady_speed"]
    assert walking_power(v) == pytest.approx((29 + 0.0053 * (60 * v) ** 2) * 4.184 / 60, rel=1e-12)
    assert f"costs {walking_power(v):.3g} W/kg gross" in text
    row = next(ln for ln in text.splitlines() if ln.startswith("| 1 | 0.025, 0.0353553390593, 0.05 |"))
    assert row.split(" | ")[3] == "2.000"  # V ~ a^2 fitted back from the table
    # the fixed-power reading: P = the seed's own power at the middle amplitude, found on every design line
    assert "at P = " in text and "at P = — W" not in text
    assert "## Above the critical speed?" in text and "## From rest, on the road" in text
    # without the optimal gait's section (--no-optimal) the page says so in its command
    assert "## The optimal periodic gait" not in text and "--small --no-optimal" in text


def test_the_generator_on_a_tiny_grid_writes_the_page_from_its_sweeps_and_resumes(tmp_path, capsys):
    from bike_pin.reports.steady_gaits import generate
    from bike_pin.studies.sweeps import load_table

    out, cache = tmp_path / "docs", tmp_path / "cache"
    assert generate(out, cache=cache, small=True, workers=2, quiet=True) == 0
    text = (out / "steady_gaits.md").read_text()
    for name in ("seed_map_free.png", "seed_map_limited.png"):
        assert (out / name).stat().st_size > 10_000
    stored = load_table(cache)
    cruise = stored[(stored["scenario"] == "cruise") & stored["steady"].astype(bool)]
    # the page's fastest gait without limits is the stored table's (the maps' cruise rows without limits)
    free = cruise[(cruise["human_limits"] == "off") & cruise["max_lean_torque"].isna()]
    assert len(free)
    assert f"steady speed **{free['steady_speed'].max():.4g} m/s**" in text
    capsys.readouterr()
    assert generate(out, cache=cache, small=True, workers=2) == 0
    err = capsys.readouterr().err
    assert "computed in" in err and all(" 0 computed" in ln for ln in err.splitlines() if "computed in" in ln)


# ---------------------------------------------------------------------------------------------
# the optimal periodic gait's section: the targets from the maps (fast), a tiny solve through the writer (slow)
# ---------------------------------------------------------------------------------------------
def _maps_for_targets():
    limited = _table([
        dict(amplitude=0.2, frequency=1.0, status="steady", steady_speed=0.61234, mean_positive_power=20.0),
        dict(amplitude=0.3, frequency=1.5, status="steady", steady_speed=0.81523, mean_positive_power=38.0,
             mean_input_power=3.3, cost_of_transport=0.0065, metabolic_power=181.0, max_abs_delta_gait=0.5,
             max_abs_rho=0.3, max_abs_phi_r=0.05, peak_tau_delta=9.0, peak_tau_rho=60.0),
        dict(amplitude=0.4, frequency=2.0, status="rate_limit", steady_speed=1.1, mean_positive_power=50.0),
    ])
    free = _table([dict(amplitude=0.5, frequency=2.5, status="steady", steady_speed=1.4471, mean_positive_power=160.0)])
    return {"seed_map_limited": limited, "seed_map_free": free}


def test_the_optimal_gaits_targets_are_the_maps_fastest_steady_speeds_and_their_commands_parse():
    from bike_pin.cli import build_parser
    from bike_pin.reports.steady_optimal import command, road_friction, target_settings
    from bike_pin.studies.steady_gaits import nearest_steady, optimal_targets

    tables = _maps_for_targets()
    tg = optimal_targets(tables)
    assert [t["speed"] for t in tg] == [0.815, 1.45]  # the rate_limit row is not steady: not a target
    assert [t["map"] for t in tg] == ["seed_map_limited", "seed_map_free"]
    assert optimal_targets(tables, small=True) == tg[:1]
    assert optimal_targets({"seed_map_limited": tables["seed_map_limited"].iloc[2:]}) == []
    assert float(nearest_steady(tables["seed_map_limited"], 0.7)["steady_speed"]) == 0.61234
    assert float(nearest_steady(tables["seed_map_limited"], 1.0)["steady_speed"]) == 0.81523
    # the printed command gives back the page's settings (the road set's dry-asphalt friction, 0.8)
    s = target_settings(0.815, nodes=30, max_iter=500)
    assert road_friction() == 0.8 and s.friction == 0.8
    args = build_parser().parse_args(command(s).split()[1:])
    assert (args.speed, args.friction, args.nodes, args.max_iter, args.resistance) == (0.815, 0.8, 30, 500, "road")


def test_the_optimal_gait_section_prints_its_solve_against_both_sinusoids_or_says_it_did_not_converge(tmp_path):
    from bike_pin.reports.steady_optimal import command, figure_name, run_targets, section
    from bike_pin.studies.steady_gaits import optimal_targets

    tables = _maps_for_targets()
    tg = optimal_targets(tables, small=True)
    # at the collocation points only: on 12 intervals (no coarse solve below them) the sinusoid-restricted
    # problem with the friction also between the points reaches IPOPT's 1000 iterations (the page's 40
    # intervals converge); the section's text is what this test checks
    res = run_targets(tg, nodes=12, quiet=True, friction_points=0)
    text = "\n".join(section(res, tables, tmp_path))
    assert (tmp_path / figure_name(res[0])).stat().st_size > 10_000 and f"]({figure_name(res[0])})" in text
    sm = res[0]["summary"]
    o, b = sm["optimum"], sm["best_sinusoid"]
    assert "`" + command(res[0]["settings"]) + "`" in text
    assert o["solver_success"] and b["solver_success"], (o["solver_status"], b["solver_status"])
    # the optimum is warm-started from the sinusoid, a feasible point of its NLP: it costs no more
    assert o["mean_positive_power"] <= b["mean_positive_power"] * (1 + 1e-6)
    assert abs(o["mean_speed"] - 0.815) < 1e-6
    assert o["friction_needed"]["front"] <= 0.8 + 1e-6 and o["friction_needed"]["rear"] <= 0.8 + 1e-6
    assert f"| mean positive power [W] | {o['mean_positive_power']:.4g} | {b['mean_positive_power']:.4g} | 38 |" in text
    saved = 100 * (b["mean_positive_power"] - o["mean_positive_power"]) / b["mean_positive_power"]
    assert f"**The optimum saves** {saved:.3g} % of the NLP sinusoid's" in text
    assert f"{100 * (38 - o['mean_positive_power']) / 38:.3g} % of the map gait's (38 W at 0.8152 m/s" in text
    assert ("**The proof holds**" if sm["proof_holds"] else "**The proof fails**") in text
    # an iteration limit: the page prints the status and claims no saving
    cut = run_targets(tg, nodes=12, max_iter=3, quiet=True)
    text = "\n".join(section(cut, tables))
    assert "**did not converge**" in text and "Maximum_Iterations_Exceeded" in text
    assert "claims no saving" in text and "The optimum saves" not in text and "No proof" in text


def _power_result(power, speed, holds=True, success=True):
    from bike_pin.reports.steady_optimal import POWER_TARGETS, road_friction
    from bike_pin.studies.optimal_gait import CruiseSettings

    s = CruiseSettings(max_power=power, resistance="road", friction=road_friction(), nodes=40, max_iter=1000)
    o = {"solver_status": "Solve_Succeeded" if success else "Maximum_Iterations_Exceeded", "solver_success": success,
         "iterations": 123, "period": 0.592, "mean_speed": speed, "mean_positive_power": power,
         "mean_input_power": power * 0.99, "peak_tau": {"delta": 14.4, "rho": 86.1},
         "peak_rate": {"delta": 4.2, "rho": 1.1}, "friction_needed": {"rear": 0.298, "front": 0.760}}
    pr = {"holds": holds, "status": "finished" if holds else "skid", "simulated_mean_speed": speed,
          "simulated_mean_power": power, "max_friction_utilization": {"rear": 0.3, "front": 0.7602}}
    return {"power": power, "why": dict(POWER_TARGETS).get(power, ""), "settings": s,
            "summary": {"optimum": o, "proof": pr if success else None}, "wall": 60.0}


def test_the_power_section_tabulates_each_power_and_answers_from_a_proved_optimum():
    from bike_pin.cli import build_parser
    from bike_pin.reports.steady_optimal import POWER_TARGETS, power_command, power_section

    assert [p for p, _ in POWER_TARGETS] == [50.0, 100.0]
    res = [_power_result(50.0, 4.956), _power_result(100.0, 6.2, holds=False)]
    text = "\n".join(power_section(res))
    cmd = power_command(res[0]["settings"])
    assert f"| 50 | `{cmd}` | Solve_Succeeded, 123 it | 0.592 | 4.956 | 50 | 49.5 | 14.4 / 86.1 | 4.2 / 1.1 | " \
           "0.298 / 0.76 | holds: `finished`, simulated 4.956 m/s at 50 W, friction needed 0.76 |" in text
    assert "| 100 |" in text and "fails: `skid`" in text
    # the answer comes from the fastest optimum whose proof holds: 50 W here, not the faster 100 W that skids
    assert "**The answer**: at 50 W a person keeps the seed bicycle at 4.96 m/s (17.8 km/h)" in text
    # the printed command is one the command line takes back, to the same problem
    a = build_parser().parse_args(cmd.split()[1:])
    assert (a.max_power, a.friction, a.nodes, a.max_iter, a.resistance) == (50.0, 0.8, 40, 1000, "road")
    # nothing proved: no answer
    text = "\n".join(power_section([_power_result(50.0, 4.9, holds=False), _power_result(100.0, 0, success=False)]))
    assert "**No answer here**" in text and "**The answer**" not in text and "none (did not converge)" in text
