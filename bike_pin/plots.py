"""Figures (matplotlib, imported here only): eigenvalues against speed, run panels."""
from __future__ import annotations

import numpy as np


def _plt():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover
        raise ImportError("plots need matplotlib: pip install matplotlib") from exc
    return plt


def _save(fig, path) -> None:
    from .simulate import atomic_write

    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110))


def plot_eigenvalues(res: dict, path, title: str = None) -> None:
    """Real (solid) and imaginary (dotted) parts of the eigenvalues against speed (Fig. 3-6)."""
    plt = _plt()
    speeds = np.asarray(res["speeds"])
    ev = np.array([np.asarray(e) for e in res["eigenvalues"]])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if speeds.size == 1:
        ax.plot(np.repeat(speeds, ev.shape[1]), ev[0].real, "o", label="Re")
        ax.plot(np.repeat(speeds, ev.shape[1]), ev[0].imag, "x", label="Im")
    else:
        ax.plot(speeds, ev.real, "-", color="C0", lw=1.4)
        ax.plot(speeds, np.abs(ev.imag), ":", color="C1", lw=1.2)
        ax.plot([], [], "-", color="C0", label="real part")
        ax.plot([], [], ":", color="C1", label="|imaginary part|")
    for lo, hi in res.get("stable_intervals", []):
        a = speeds[0] if lo is None else lo
        b = speeds[-1] if hi is None else hi
        ax.axvspan(a, b, color="green", alpha=0.08)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("forward speed v [m/s]")
    ax.set_ylabel("eigenvalue [1/s]")
    ax.set_title(title or f"{res['params']}: {res['controller']} (shaded: stable)")
    re = ev.real[np.isfinite(ev.real)]
    if re.size:
        lim = max(10.0, min(np.percentile(np.abs(re), 95) * 1.3, 40.0))
        ax.set_ylim(-lim, lim)
    ax.legend(loc="lower left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_run(result, path, title: str = None) -> None:
    """The six panels of Fig. 7/8/9: rear-contact path, theta, roll, steer, lean, rear-wheel rate."""
    plt = _plt()
    t = result.t
    fig, axs = plt.subplots(3, 2, figsize=(10, 9))
    ax = axs[0, 0]
    ax.plot(result.coord("x_r"), result.coord("y_r"))
    ax.set_xlabel("x_r [m]")
    ax.set_ylabel("y_r [m]")
    ax.set_title("(a) trajectory of the rear contact point")
    ax.axis("equal")
    panels = [(axs[0, 1], result.coord("theta_r"), "theta_r [rad]", "(b) yaw theta vs t"),
              (axs[1, 0], result.coord("phi_r"), "phi_r [rad]", "(c) roll angle"),
              (axs[1, 1], result.coord("delta"), "delta [rad]", "(d) steering angle"),
              (axs[2, 0], result.coord("rho") if "rho" in result.q_names else np.zeros_like(t),
               "rho [rad]", "(e) lean angle"),
              (axs[2, 1], result.speed("psi_r"), "psi_r_dot [rad/s]", "(f) rear-wheel angular velocity")]
    for a, y, lab, tit in panels:
        a.plot(t, y)
        a.set_xlabel("t [s]")
        a.set_ylabel(lab)
        a.set_title(tit)
    for _, t0, t1 in result.segments[1:]:
        for a, *_ in panels:
            a.axvline(t0, color="gray", lw=0.7, ls="--")
    for a in axs.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title or f"{result.meta.get('scenario', 'run')}: {result.status}")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
