"""The live viewer: a meshcat server on 127.0.0.1, the run streamed through Pinocchio's ``MeshcatVisualizer``.

:func:`live_replay` (``bike-pin view run.npz``) starts a :class:`MeshcatServer` bound to
127.0.0.1, prints its URL and streams the run through Pinocchio's
:class:`pinocchio.visualize.MeshcatVisualizer`; the server process it started is stopped when it
returns.
"""
from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import time

import numpy as np

from .frames import choose_fps, wheel_rate_max
from .limits import TIMEOUT_RANGE
from .scene import FOLLOW_NODES, RawCommand, Scene, require_meshcat, set_property

_SERVER_CODE = r"""
import sys, tornado.web
_listen = tornado.web.Application.listen
def listen(self, port, address=None, **kw):
    return _listen(self, port, address="127.0.0.1", **kw)
tornado.web.Application.listen = listen
from meshcat.servers.zmqserver import ZMQWebSocketBridge
bridge = ZMQWebSocketBridge(host="127.0.0.1")
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
try:
    bridge.run()
except KeyboardInterrupt:
    pass
"""


class MeshcatServer:
    """A meshcat server subprocess whose web and ZMQ sockets listen on 127.0.0.1 only.

    meshcat's own ``meshcat-server`` binds its web server to all interfaces;
    this one patches tornado's ``listen`` to the loopback address. Use as a
    context manager: the process is terminated (then killed) on exit.

    Attributes
    ----------
    proc : subprocess.Popen
    zmq_url, web_url : str
    """

    def __init__(self, startup_timeout: float = 30.0):
        require_meshcat()
        import queue
        import threading

        # the server's log goes to a temporary file: a pipe nobody reads would fill and block it
        self._log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen([sys.executable, "-u", "-c", _SERVER_CODE], stdout=subprocess.PIPE,
                                     stderr=self._log, stdin=subprocess.DEVNULL, start_new_session=True)
        self.zmq_url = self.web_url = None
        lines: queue.Queue[str | None] = queue.Queue()

        def pump(stream):  # the server's stdout, line by line; None at its end
            for raw in iter(stream.readline, b""):
                lines.put(raw.decode(errors="replace").strip())
            lines.put(None)

        threading.Thread(target=pump, args=(self.proc.stdout,), daemon=True).start()
        deadline = time.monotonic() + startup_timeout
        try:
            while self.web_url is None:
                try:
                    line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
                except queue.Empty:
                    raise OSError(f"the meshcat server did not start within {startup_timeout} s") from None
                if line is None:
                    self.proc.wait(5.0)
                    err = self.log().strip().splitlines()[-1:]
                    raise OSError(f"the meshcat server exited with code {self.proc.returncode}: {' '.join(err)}")
                if line.startswith("zmq_url="):
                    self.zmq_url = line[len("zmq_url="):]
                elif line.startswith("web_url="):
                    self.web_url = line[len("web_url="):]
        except BaseException:
            self.stop()
            raise

    def stop(self) -> None:
        """Terminate the server process and wait for it."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5.0)
        self._log.close()

    def log(self) -> str:
        """What the server wrote to stderr so far."""
        self._log.seek(0)
        return self._log.read().decode(errors="replace")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def _wait_for_browser(vis, timeout: float | None) -> bool:
    """Block until a browser has connected (``timeout`` None: forever)."""
    import zmq

    sock = vis.window.zmq_socket
    sock.send(b"wait")
    if timeout is None:
        sock.recv()
        return True
    if sock.poll(int(max(0.0, timeout) * 1000), zmq.POLLIN):
        sock.recv()
        return True
    # the REQ socket now waits for a reply that will not come: replace it
    sock.setsockopt(zmq.LINGER, 0)
    sock.close()
    vis.window.connect_zmq()
    return False


def live_replay(result, speed: float = 1.0, fps: float | None = None, wait: bool = False,
                timeout: float = 60.0, open_browser: bool = False, out=None) -> dict[str, object]:
    """Replay a run in meshcat through Pinocchio's ``MeshcatVisualizer``.

    Starts a :class:`MeshcatServer` on 127.0.0.1, prints its URL, waits for a
    browser (``timeout`` seconds, or forever with ``wait``), streams the
    key frames at ``speed`` x real time with ``MeshcatVisualizer.display``,
    then loads the whole run as a meshcat animation (paused) so the page can
    still be scrubbed. With ``wait`` it keeps serving until Ctrl-C. The server
    process is stopped before returning.

    Parameters
    ----------
    result : SimulationResult
    speed : float
        Playback speed factor.
    fps : float, optional
        Frames per second sent [1/s] (default :func:`choose_fps`, at most 60).
    wait : bool
        Wait for a browser without limit and keep serving after the replay.
    timeout : float
        Without ``wait``: give up if no browser connects within this time [s].
    open_browser : bool
        Open the URL with :mod:`webbrowser`.
    out : file, optional
        Where messages go (default ``sys.stdout``).

    Returns
    -------
    dict
        ``url``, ``server_pid``, ``browser`` (bool: one connected),
        ``frames`` (number of configurations displayed), ``fps``.
    """
    require_meshcat()
    import contextlib
    import io

    import meshcat
    from pinocchio.visualize import MeshcatVisualizer

    out = out or sys.stdout
    if not wait and not (isinstance(timeout, (int, float)) and TIMEOUT_RANGE[0] < timeout <= TIMEOUT_RANGE[1]):
        raise ValueError(f"timeout must be > {TIMEOUT_RANGE[0]:g} and <= {TIMEOUT_RANGE[1]:g} s, got {timeout!r}")
    if fps is None:
        fps = min(60, choose_fps(wheel_rate_max(result), speed))
    scene = Scene(result, fps, speed)
    info: dict[str, object] = {"browser": False, "frames": 0, "fps": scene.fps}
    with MeshcatServer() as server:
        info.update(url=server.web_url, server_pid=server.proc.pid)
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own banner
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        try:
            print(f"meshcat viewer: {server.web_url}", file=out, flush=True)
            if open_browser:
                import webbrowser

                webbrowser.open(server.web_url, new=2)
            if not wait:
                print(f"waiting up to {timeout:g} s for a browser (use --wait to wait without limit)",
                      file=out, flush=True)
            if not _wait_for_browser(vis, None if wait else timeout):
                print("no browser connected; stopping the server", file=out, flush=True)
                return info
            # the scene is sent after a browser has connected: with meshcat 0.3.2 a scene loaded
            # before the first websocket opens left the server unresponsive
            viz = MeshcatVisualizer(scene.model.pin_model, scene.gmodel, scene.gmodel)
            viz.initViewer(viewer=vis)
            viz.loadViewerModel(rootNodeName="bike")
            for c in scene.static_commands(root="/unused"):
                if not c["path"].startswith("/unused"):
                    vis.window.send(RawCommand(c))
            for i in range(len(scene.trace_chunks)):
                vis.window.send(RawCommand(set_property(f"/trace/c{i:04d}", "visible", False)))
            viz.display(scene.model.to_pin(scene.q[0]))
            info["browser"] = True
            targets = scene.camera_targets()
            chunk_start = [k0 for k0, _ in scene.trace_chunks]
            shown = 0
            start = time.monotonic()
            k = 0
            n = len(scene.times)
            while k < n:
                viz.display(scene.model.to_pin(scene.q[k]))
                T = np.eye(4)
                T[:3, 3] = -targets[k]
                for node in FOLLOW_NODES:
                    vis[node].set_transform(T)
                while shown < len(chunk_start) and chunk_start[shown] <= k:
                    vis.window.send(RawCommand(set_property(f"/trace/c{shown:04d}", "visible", True)))
                    shown += 1
                info["frames"] = int(info["frames"]) + 1
                # next frame due at its playback time; skip frames when late
                now = time.monotonic() - start
                k_next = max(k + 1, int(math.floor(now * scene.fps)) + 1)
                if k_next < n:
                    delay = scene.times[k_next] - (time.monotonic() - start)
                    if delay > 0:
                        time.sleep(delay)
                k = k_next
            vis.window.send(RawCommand(scene.animation_command(root="/bike/visuals", play=False, per_geometry=True)))
            print(f"replayed {scene.times[-1]:.2f} s in {time.monotonic() - start:.2f} s; "
                  "the page keeps a scrubbable animation", file=out, flush=True)
            if wait:
                print("serving until Ctrl-C", file=out, flush=True)
                try:
                    while server.proc.poll() is None:
                        time.sleep(0.5)
                except KeyboardInterrupt:
                    pass
        finally:
            with contextlib.suppress(Exception):
                vis.window.zmq_socket.setsockopt(__import__("zmq").LINGER, 0)
                vis.window.zmq_socket.close()
    return info
