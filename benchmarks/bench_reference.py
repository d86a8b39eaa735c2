"""Timing of the sympy reference model's right-hand side.

Run ``python benchmarks/bench_reference.py [preset ...]``.

:func:`time_reference_rhs` times :meth:`ReferenceModel.accelerations`
(lambdified with ``cse=True`` on the ``math`` module, plus the numpy
nonholonomic elimination); :func:`time_reference_rhs_compiled` the same with
the symbolic terms compiled to C by sympy's C printer and gcc
(:mod:`bike_pin.reference.compiled`).
"""
from __future__ import annotations

import sys
import time
import warnings

import numpy as np

from bike_pin.params import InertiaWarning, get_preset
from bike_pin.reference import ReferenceModel


def _model(preset: str) -> ReferenceModel:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaWarning)
        return ReferenceModel(get_preset(preset))


def _state(model: ReferenceModel):
    """A generic admissible state (not upright) with nonzero inputs."""
    rho = 0.2 if model.has_rider else 0.0
    q = model.complete_configuration(0.3, 0.4, rho=rho, theta_r=0.7, psi_r=1.0, psi_f=2.0)
    u = np.array([0.3, -5.0 / model.params.rear_wheel.radius, -0.4, 0.2][: len(model.u_names)])
    tau = np.array([1.0, 5.0][: len(model.tau_names)])
    return q, u, tau


def _median_us(fn, n_calls: int, warmup: int = 50) -> float:
    for _ in range(warmup):
        fn()
    times = np.empty(n_calls)
    clock = time.perf_counter
    for i in range(n_calls):
        t0 = clock()
        fn()
        times[i] = clock() - t0
    return float(np.median(times) * 1e6)


def time_reference_rhs(preset: str, n_calls: int = 1000) -> float:
    """Median wall time of one reference ``accelerations`` call [us].

    Parameters
    ----------
    preset : str
        Parameter preset name (``"seed"``, ``"meijaard2007"``).
    n_calls : int
        Number of timed calls (after 50 warm-up calls).

    Returns
    -------
    float
        Median time per call [microseconds].
    """
    model = _model(preset)
    q, u, tau = _state(model)
    return _median_us(lambda: model.accelerations(q, u, tau), n_calls)


def time_reference_rhs_compiled(preset: str, n_calls: int = 1000) -> float:
    """Median wall time of one ``accelerations`` call with C-compiled terms [us].

    Builds the C library first (a few seconds, not timed) and checks that it
    reproduces the lambdified accelerations.

    Raises
    ------
    RuntimeError
        If no C compiler is available or compilation fails.
    """
    from bike_pin.reference.compiled import CompiledTerms

    model = _model(preset)
    compiled = CompiledTerms(model)
    try:
        q, u, tau = _state(model)
        a_ref, a_c = model.accelerations(q, u, tau), compiled.accelerations(q, u, tau)
        if not np.allclose(a_c, a_ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(a_ref))):
            raise RuntimeError(f"compiled terms disagree: {a_c} vs {a_ref}")
        return _median_us(lambda: compiled.accelerations(q, u, tau), n_calls)
    finally:
        compiled.close()


def main(argv=None) -> None:
    presets = (argv if argv else sys.argv[1:]) or ["seed", "meijaard2007"]
    for preset in presets:
        t0 = time.perf_counter()
        model = _model(preset)
        print(f"{preset}: build {time.perf_counter() - t0:.2f} s "
              f"(derive {model.derive_seconds:.2f} s, lambdify {model.lambdify_seconds:.2f} s, "
              f"once per structure and process)")
        print(f"{preset}: lambdified accelerations {time_reference_rhs(preset):8.1f} us/call (median)")
        try:
            print(f"{preset}: compiled    accelerations {time_reference_rhs_compiled(preset):8.1f} us/call (median)")
        except RuntimeError as exc:
            print(f"{preset}: compiled variant unavailable: {exc}")


if __name__ == "__main__":
    main()
