"""Browser replay (bike_pin.replay): HTML export, frame-rate rule, live meshcat server, headless Chromium."""
import json
import math
import os
import re
import subprocess
import sys
import tempfile

import numpy as np
import pytest

pytest.importorskip("meshcat")

from helpers import files_in  # noqa: E402

from bike_pin import replay  # noqa: E402
from bike_pin.model.urdf import COLORS  # noqa: E402

CHROMIUM = replay.find_chromium()
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")


@pytest.fixture(scope="module")
def short_run():
    """A 3 s propulsion run of the seed bicycle (rider present, wheels turning)."""
    from bike_pin import scenarios

    result, _ = scenarios.run("propulsion", "seed", duration=3.0, switch_time=1.5)
    return result


@pytest.fixture(scope="module")
def short_html(short_run, tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "run.html"
    replay.export_html(short_run, path)
    return path


# ---------------------------------------------------------------------------
# frame-rate rule
def test_fps_rule_keeps_the_spin_per_frame_below_the_symmetry_angle():
    for omega in (0.0, 3.0, 10.0, 20.0):
        for speed in (0.5, 1.0, 2.0):
            fps = replay.choose_fps(omega, speed)
            assert replay.MIN_FPS <= fps <= replay.MAX_FPS
            assert omega * speed / fps <= replay.SPOKE_SYMMETRY * replay.STEP_FRACTION + 1e-12
    # the seed wheels at ~10 rad/s: 10 / (pi/16) = 50.9 -> 51 fps
    assert replay.choose_fps(10.0) == 51
    assert replay.choose_fps(1.0) == replay.MIN_FPS
    with pytest.warns(UserWarning, match="capped"):
        assert replay.choose_fps(100.0) == replay.MAX_FPS
    with pytest.raises(ValueError, match="choose_fps needs omega_max >= 0 and speed > 0"):
        replay.choose_fps(1.0, speed=0.0)


def test_wheel_rate_is_measured_from_the_run(short_run):
    omega = replay.wheel_rate_max(short_run)
    i = list(short_run.q_names).index("psi_r")
    expect = np.max(np.abs(np.diff(short_run.q[:, i]) / np.diff(short_run.t)))
    assert omega >= expect > 0


# ---------------------------------------------------------------------------
# HTML export
def test_html_is_offline_and_contains_the_animation(short_html, short_run):
    text = short_html.read_text(encoding="utf-8")
    # no script/link/img/iframe pulls anything from the network
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)\s*=\s*[\"']?(https?:)?//", text, re.I)
    assert not re.search(r"(src|href)\s*=\s*[\"'](https?:)?//", text, re.I)
    assert "fetch(\"http" not in text and "import(\"http" not in text
    assert "MeshCat" in text  # meshcat's viewer script is inlined
    scene = json.loads(re.search(r'<script type="application/json" id="bike-pin-scene">(.*?)</script>',
                                 text, re.S).group(1))
    import base64

    import umsgpack

    cmds = [umsgpack.unpackb(base64.b64decode(c)) for c in scene["commands"]]
    types = [c["type"] for c in cmds]
    assert types.count("set_animation") == 1
    anim = cmds[types.index("set_animation")]
    paths = {a["path"] for a in anim["animations"]}
    assert {"/bike/psi_r", "/bike/psi_f", "/bike/rho", "/bike/delta", "/bike"} <= paths
    assert any(p.startswith("/trace/") for p in paths)  # the growing trace of the rear contact
    set_paths = {c["path"] for c in cmds if c["type"] == "set_object"}
    assert "/ground/plane" in set_paths and "/ground/grid" in set_paths
    span = float(short_run.t[-1] - short_run.t[0])
    assert scene["info"]["duration"] == pytest.approx(span)


def test_html_frame_rate_follows_the_rule(short_run, tmp_path):
    path = tmp_path / "fast.html"
    replay.export_html(short_run, path, speed=4.0)
    info = json.loads(re.search(r'id="bike-pin-scene">(.*?)</script>', path.read_text(), re.S).group(1))["info"]
    assert info["fps"] == replay.choose_fps(replay.wheel_rate_max(short_run), 4.0)
    span = float(short_run.t[-1] - short_run.t[0])
    assert info["duration"] == pytest.approx(span / 4.0)
    path2 = tmp_path / "fixed.html"
    replay.export_html(short_run, path2, fps=40)
    info2 = json.loads(re.search(r'id="bike-pin-scene">(.*?)</script>', path2.read_text(), re.S).group(1))["info"]
    assert info2["fps"] == 40 and info2["frames"] == math.ceil(span * 40 - 1e-9) + 1


@pytest.mark.slow
def test_html_of_the_20s_propulsion_run_is_below_5MB(tmp_path):
    from bike_pin import scenarios

    result, _ = scenarios.run("propulsion", "seed")
    size = replay.export_html(result, tmp_path / "prop.html")
    assert size == os.path.getsize(tmp_path / "prop.html")
    assert size < replay.HTML_SIZE_LIMIT, f"{size / 1e6:.2f} MB"


# ---------------------------------------------------------------------------
# errors
def _cli(*args):
    return subprocess.run([sys.executable, "-c", "import sys; from bike_pin.cli import main; sys.exit(main())",
                           *args], capture_output=True, text=True, timeout=120)


def test_view_missing_or_corrupt_file_is_a_clean_error(tmp_path):
    with pytest.raises(OSError, match="no such run file"):
        replay.load_run(tmp_path / "nope.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file")
    with pytest.raises(ValueError, match="not a run saved"):
        replay.load_run(bad)
    for path in (tmp_path / "nope.npz", bad):
        p = _cli("view", str(path), "--html", str(tmp_path / "x.html"))
        assert p.returncode == 2
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("bike-pin: error:"), p.stderr
        assert not (tmp_path / "x.html").exists()


# ---------------------------------------------------------------------------
# live viewer
def _listening(port):
    """Local addresses listening on TCP ``port`` (from /proc/net/tcp, tcp6)."""
    out = []
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(name):
            continue
        with open(name) as f:
            for line in f.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                addr, p = local.split(":")
                if state == "0A" and int(p, 16) == port:
                    out.append(addr)
    return out


@pytest.mark.skipif(not os.path.exists("/proc/net/tcp"), reason="needs Linux /proc/net/tcp")
def test_meshcat_server_listens_on_loopback_only_and_stops():
    with replay.MeshcatServer() as server:
        assert server.web_url.startswith("http://127.0.0.1:")
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        web_port = int(re.search(r":(\d+)/", server.web_url).group(1))
        zmq_port = int(server.zmq_url.rsplit(":", 1)[1])
        for port in (web_port, zmq_port):
            addrs = _listening(port)
            assert addrs, f"nothing listens on {port}"
            assert set(addrs) == {"0100007F"}, addrs  # 127.0.0.1 only, not 0.0.0.0 or ::
        pid = server.proc.pid
    assert server.proc.poll() is not None
    assert not os.path.exists(f"/proc/{pid}") or "zombie" in open(f"/proc/{pid}/status").read().lower()


def test_live_replay_without_browser_gives_up_and_stops_the_server(short_run):
    import io

    out = io.StringIO()
    info = replay.live_replay(short_run, timeout=0.3, out=out)
    assert info["browser"] is False and info["frames"] == 0
    assert info["url"].startswith("http://127.0.0.1:")
    assert info["url"] in out.getvalue() and "no browser connected" in out.getvalue()
    assert not os.path.exists(f"/proc/{info['server_pid']}")


@pytest.mark.browser
@needs_chromium
def test_live_replay_streams_to_a_real_browser(short_run):
    """Headless Chromium opens the printed URL; the run is streamed to it, then the server stops."""
    import io

    browsers = []

    class Out(io.StringIO):
        def write(self, s):
            m = re.search(r"(http://127\.0\.0\.1:\d+/static/)", s)
            if m and not browsers:
                d = tempfile.mkdtemp(prefix="bike-pin-test-")
                browsers.append(subprocess.Popen(
                    [CHROMIUM, *replay.CHROMIUM_FLAGS, f"--user-data-dir={d}", "--remote-debugging-port=0",
                     m.group(1)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
            return super().write(s)

    try:
        info = replay.live_replay(short_run, speed=3.0, timeout=60, out=Out())
    finally:
        for b in browsers:
            b.terminate()
            b.wait(10)
    assert info["browser"] is True
    assert info["frames"] >= 5
    assert not os.path.exists(f"/proc/{info['server_pid']}")


# ---------------------------------------------------------------------------
# headless Chromium on the exported HTML
def _color_fraction(img, rgb, tol=0.12):
    return float(np.mean(np.all(np.abs(img[..., :3] - np.asarray(rgb[:3])) < tol, axis=-1)))


@pytest.mark.browser
@needs_chromium
def test_html_draws_the_bicycle_and_plays(short_html, tmp_path):
    from matplotlib.image import imread

    shots = []
    for t in (0.3, 2.7):
        png = tmp_path / f"t{t}.png"
        replay.screenshot(short_html, png, t, size=(640, 480))
        shots.append(imread(png))
    a, b = shots
    assert a.shape[:2] == b.shape[:2] == (480, 640)
    for img in shots:
        assert img[..., :3].std() > 0.05, "blank canvas"
        # the bicycle's own colours (URDF materials) are on the canvas
        for part in ("wheel", "rear_frame", "rider", "head"):
            assert _color_fraction(img, COLORS[part]) > 2e-4, part
    diff = np.abs(a[..., :3] - b[..., :3]).max(axis=-1)
    assert np.mean(diff > 0.1) > 0.005, "the two times look the same: the animation does not play"


@pytest.mark.browser
@needs_chromium
def test_harness_reports_the_frozen_state(short_html, tmp_path):
    """--dump-dom shows what viewer/harness.js did: scene loaded, animation seeked to t."""
    with tempfile.TemporaryDirectory() as profile:
        p = subprocess.run([CHROMIUM, *replay.CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                            "--virtual-time-budget=3000", "--dump-dom", f"file://{short_html}#t=1.5"],
                           capture_output=True, text=True, timeout=90)
    m = re.search(r'<pre id="bike-pin-status">(.*?)</pre>', p.stdout, re.S)
    assert m, p.stderr[-500:]
    state = json.loads(m.group(1).replace("&quot;", '"'))
    assert state["ready"] is True and state["frozen"] is True
    assert state["t"] == pytest.approx(1.5)
    assert state["actions"] > 5
    assert not math.isnan(state["positions"]["psi_r"][0])


def test_replay_size_bounded_before_writing(tmp_path, run_file):
    from bike_pin.replay import MAX_FRAMES, export_html, load_run

    r = load_run(run_file)
    with pytest.raises(ValueError, match=f"at most {MAX_FRAMES}"):
        export_html(r, tmp_path / "x.html", fps=1000, speed=1e-3)
    with pytest.raises(ValueError, match="playback speed must be in"):
        export_html(r, tmp_path / "x.html", speed=0.0)
    with pytest.raises(ValueError, match="fps must be in"):
        export_html(r, tmp_path / "x.html", fps=1e9)
    assert files_in(tmp_path) == []
