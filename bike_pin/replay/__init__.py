"""Browser replay of a saved run with meshcat: live viewer, self-contained HTML, screenshots.

Three entry points, all fed by a :class:`bike_pin.simulation.SimulationResult`:

* :func:`export_html` writes **one offline HTML file** (:mod:`.html`): meshcat's viewer inlined,
  followed by the scene as the stream of meshcat commands a server would send, so no server is
  needed.  ``#t=3.5`` in the URL freezes the page at t = 3.5 s.
* :func:`live_replay` (``bike-pin view run.npz``, :mod:`.live`) starts a meshcat server bound to
  127.0.0.1, prints its URL and streams the run through Pinocchio's
  :class:`pinocchio.visualize.MeshcatVisualizer`; the server process it started is stopped when
  it returns.
* :func:`screenshot` (:mod:`.screenshot`) renders an exported HTML file at a given time with
  headless Chromium into a PNG.

Below them: :mod:`.frames` (the frame rate that keeps the wheel spin readable, the key frames,
:func:`load_run`) and :mod:`.scene` (the URDF's visual geometry, ground, grid, trace and camera as
meshcat commands).
:mod:`.limits` holds the numbers of the options (frame rates, speeds, the wait).

Re-exports only, each made on first use (PEP 562): the command line's parser reads
:mod:`.limits` without NumPy or meshcat.
"""
from ..util.lazy import lazy_exports

# imported now (standard library only): the function ``screenshot`` shares its name with its module, and a
# lazy import of the module would bind the module to this package's name ``screenshot``
from .screenshot import CHROMIUM_FLAGS, find_chromium, screenshot

#: Public name -> the submodule that defines it (imported on first access).
_LAZY = {
    **dict.fromkeys(("SPOKE_SYMMETRY", "STEP_FRACTION", "choose_fps", "load_run", "wheel_rate_max"), "frames"),
    **dict.fromkeys(("HTML_SIZE_LIMIT", "export_html", "html_string"), "html"),
    **dict.fromkeys(("MeshcatServer", "live_replay"), "live"),
    **dict.fromkeys(("GRID_COLOR", "GROUND_COLOR", "TRACE_COLOR"), "scene"),
    **dict.fromkeys(("FPS_RANGE", "MAX_FPS", "MAX_FRAMES", "MIN_FPS", "SPEED_RANGE", "TIMEOUT_RANGE"),
                    "limits"),
}

__all__ = ["CHROMIUM_FLAGS", "find_chromium", "screenshot"]
__all__ += sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
