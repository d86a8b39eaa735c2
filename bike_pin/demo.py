"""`make demo` / `bike-pin demo`: the propulsion scenario with its defaults, end to end."""
from __future__ import annotations

import sys
from pathlib import Path


def run_demo(out_dir="out/demo", quiet: bool = False) -> int:
    """Run propulsion from rest; write the run, the figure and the replay; print the summary."""
    from .plots import plot_run
    from .scenarios import run

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    progress = None
    if not quiet and sys.stderr.isatty():
        from .cli import _progress_bar

        progress = _progress_bar(True)
    print("bike_pin demo: the seed bicycle propelled from rest by steering alone (Sec. 4.4)")
    res, s = run("propulsion", "seed", progress=progress)
    if progress is not None:
        progress.done()
    run_file, fig_file, html_file = out / "propulsion.npz", out / "propulsion.png", out / "propulsion.html"
    res.save(run_file)
    plot_run(res, fig_file, title="Propulsion by steering (seed Fig. 7): gait to 12 s, then io-phi-rho")
    print(f"  status            : {s['status']} ({s['message']})")
    print(f"  speed at switch   : {s['speed_at_switch']:.4f} m/s (from rest; t = 12 s)")
    print(f"  final speed       : {s['final_speed']:.4f} m/s, final roll {s['final']['phi_r']:.2e} rad, "
          f"lean {s['final']['rho']:.2e} rad")
    print(f"  constraint errors : holonomic {s['max_holonomic_residual']:.1e}, "
          f"rolling {s['max_nonholonomic_residual']:.1e}")
    print(f"  energy            : {s['energy_initial']:.3f} J -> {s['energy_final']:.3f} J (work of the rider)")
    print(f"  saved run         : {run_file}")
    print(f"  figure            : {fig_file}")
    try:
        from .replay import export_html
    except ImportError as exc:  # replay not available
        print(f"  replay            : skipped ({exc})")
    else:
        export_html(res, html_file)
        print(f"  replay (offline)  : {html_file}  (open it in a browser)")
    return 0 if s["status"] == "finished" else 1
