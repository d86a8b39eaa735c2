"""Key frames of a replay: the frame rate that keeps the wheel spin readable, the resampled run, loading a run.

Frame-rate rule (anti-aliasing of the wheel spin)
-------------------------------------------------
Each wheel carries a cross of spokes, which looks the same after a quarter
turn: :data:`SPOKE_SYMMETRY` = pi/2. A key frame every ``1/fps`` s of playback
covers ``speed/fps`` s of simulated time, during which the wheel turns by
``omega_max * speed / fps``. :func:`choose_fps` keeps that below
:data:`STEP_FRACTION` = 1/8 of the symmetry angle (pi/16 rad = 11.25 deg),
i.e. ``fps >= omega_max * speed / (SPOKE_SYMMETRY * STEP_FRACTION)``, never
below :data:`MIN_FPS` = 30 and at most :data:`MAX_FPS` = 240 (a warning is
issued when the cap is hit). For the seed's wheels at ~10 rad/s this gives
51 fps. The browser interpolates between key frames (slerp), so well below
the symmetry angle means the spin direction can never be read backwards.
"""
from __future__ import annotations

import math
import os
import warnings

import numpy as np

from .limits import FPS_RANGE as FPS_RANGE  # re-exported: defined in .limits (the parser reads them there)
from .limits import MAX_FPS, MAX_FRAMES, MIN_FPS
from .limits import SPEED_RANGE as SPEED_RANGE

#: Angle after which a wheel's spoke cross looks the same [rad].
SPOKE_SYMMETRY = math.pi / 2
#: Largest wheel rotation per key frame as a fraction of :data:`SPOKE_SYMMETRY`.
STEP_FRACTION = 1.0 / 8.0

_WHEEL_JOINTS = ("psi_r", "psi_f")


def wheel_rate_max(result) -> float:
    """Largest wheel spin rate of a run.

    Parameters
    ----------
    result : SimulationResult
        A run with ``t`` (N,) [s] and ``q`` (N, nq) in the seed's order.

    Returns
    -------
    float
        ``max |d psi/dt|`` over both wheels [rad/s] (finite differences of
        ``q``; 0 for a run with fewer than two samples).
    """
    t = np.asarray(result.t, float)
    if t.size < 2:
        return 0.0
    names = list(result.q_names)
    rates = [0.0]
    for j in _WHEEL_JOINTS:
        if j in names:
            psi = np.asarray(result.q, float)[:, names.index(j)]
            dt = np.diff(t)
            ok = dt > 0
            if ok.any():
                rates.append(float(np.max(np.abs(np.diff(psi)[ok] / dt[ok]))))
    return max(rates)


def choose_fps(omega_max: float, speed: float = 1.0) -> int:
    """Key-frame rate at which a wheel spinning at ``omega_max`` does not alias.

    Parameters
    ----------
    omega_max : float
        Largest wheel spin rate [rad/s].
    speed : float
        Playback speed factor (2 = twice as fast as real time).

    Returns
    -------
    int
        ``ceil(omega_max * speed / (SPOKE_SYMMETRY * STEP_FRACTION))`` clipped
        to [MIN_FPS, MAX_FPS] [1/s]; see the module docstring.
    """
    if not (math.isfinite(omega_max) and math.isfinite(speed)) or speed <= 0 or omega_max < 0:
        raise ValueError(f"choose_fps needs omega_max >= 0 and speed > 0, got {omega_max}, {speed}")
    need = math.ceil(omega_max * speed / (SPOKE_SYMMETRY * STEP_FRACTION) - 1e-9)
    if need > MAX_FPS:
        warnings.warn(f"wheel spin {omega_max:.3g} rad/s at speed x{speed:g} needs {need} fps; "
                      f"capped at {MAX_FPS} (the spin may alias)", stacklevel=2)
    return int(min(MAX_FPS, max(MIN_FPS, need)))


def check_result(result) -> None:
    """Raise ValueError unless ``result`` is a run: finite ``t`` (N,) increasing, finite ``q`` (N, nq)."""
    for attr in ("t", "q", "q_names", "meta"):
        if not hasattr(result, attr):
            raise ValueError(f"not a SimulationResult: it has no '{attr}'")
    t, q = np.asarray(result.t, float), np.asarray(result.q, float)
    if t.ndim != 1 or t.size < 1:
        raise ValueError(f"run has no samples (t has shape {t.shape})")
    if q.shape != (t.size, len(result.q_names)):
        raise ValueError(f"run is inconsistent: q has shape {q.shape}, expected ({t.size}, {len(result.q_names)})")
    if not np.all(np.isfinite(q)) or not np.all(np.isfinite(t)):
        raise ValueError("run contains non-finite values in t or q")
    if t.size > 1 and np.any(np.diff(t) < 0):
        raise ValueError("run's time stamps are not increasing")
    check_info(result)


#: The run's info the replay reads, and the types a file of ``bike-pin simulate --out`` gives them.
INFO_TYPES = {"status": (str,), "message": (str,), "success": (bool,), "t_event": (int, float, type(None)),
              "rhs_evaluations": (int,), "wall_time_s": (int, float), "segments": (list, tuple),
              "projection_correction": (int, float), "meta": (dict,)}
#: Entries of ``meta`` the replay and the model rebuild read, and their types.
META_TYPES = {"scenario": (str,), "params": (str,), "params_set": (dict,)}


def check_info(result) -> None:
    """ValueError naming the field when the run's info or metadata has another type than a saved run's."""
    for name, types in INFO_TYPES.items():
        if hasattr(result, name):
            v = getattr(result, name)
            if not isinstance(v, types) or (isinstance(v, bool) and bool not in types):
                raise ValueError(f"its {name} is a {type(v).__name__}, expected "
                                 f"{' or '.join(t.__name__ for t in types)}: not a run saved by `bike-pin simulate`")
    for s in getattr(result, "segments", ()) or ():
        if not (isinstance(s, (list, tuple)) and len(s) == 3 and isinstance(s[0], str)):
            raise ValueError(f"its segments must be (name, t_start, t_end) triples, got {s!r}")
    for name, types in META_TYPES.items():
        if name in result.meta and not isinstance(result.meta[name], types):
            raise ValueError(f"its meta[{name!r}] is a {type(result.meta[name]).__name__}, expected "
                             f"{' or '.join(t.__name__ for t in types)}")


def resample(result, fps: float, speed: float):
    """Key frames: playback times (K,) [s] and configurations (K, nq), seed order."""
    t = np.asarray(result.t, float)
    q = np.asarray(result.q, float)
    if t.size == 1 or t[-1] <= t[0]:
        return np.zeros(1), q[:1].copy()
    duration = (t[-1] - t[0]) / speed  # playback seconds
    n_frames = duration * fps
    if not n_frames <= MAX_FRAMES:
        raise ValueError(f"the replay would have {n_frames:.3g} key frames ({t[-1] - t[0]:g} s of run / "
                         f"speed {speed:g} x {fps:g} fps); at most {MAX_FRAMES}: raise the speed or lower the fps")
    k = int(math.floor(n_frames + 1e-9))
    tp = np.arange(k + 1) / fps
    if tp[-1] < duration - 1e-9:
        tp = np.append(tp, duration)
    ts = t[0] + tp * speed
    qs = np.stack([np.interp(ts, t, q[:, i]) for i in range(q.shape[1])], axis=1)
    return tp, qs


def load_run(path):
    """Load a ``.npz`` run for replay, turning every failure into ValueError/OSError with the path."""
    from ..simulation import SimulationResult

    p = os.fspath(path)
    if not os.path.exists(p):
        raise OSError(f"no such run file: {p}")
    try:
        result = SimulationResult.load(p)
    except OSError as exc:
        raise OSError(f"cannot read run file {p}: {exc}") from exc
    except Exception as exc:  # zip/npz/JSON errors of a corrupt file
        raise ValueError(f"{p} is not a run saved by `bike-pin simulate --out` ({type(exc).__name__}: {exc})") from exc
    try:
        check_result(result)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from exc
    return result
