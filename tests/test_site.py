"""The documentation site, built for real and opened in headless Chromium.

One build (``python -m sphinx -W --keep-going``, as ``make docs`` runs it, into a temporary
directory), then three pages in Chromium with networking disabled (every host name resolves to
nothing): the index, a gallery example with its figure and an API page, plus the physics page for
the math. Checked: the build has no warning, the figure is on the page and not blank, MathJax has
typeset the equations (its output elements in the DOM), and nothing is fetched from the network
(no remote resource in the built HTML/CSS, no page request in Chromium's network log).
"""
import html
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest

from bike_pin.replay.screenshot import CHROMIUM_FLAGS, find_chromium

pytestmark = [pytest.mark.browser, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = find_chromium()
#: The Python modules of the ``docs`` extra (pyproject.toml), by import name.
DOCS_MODULES = ("sphinx", "numpydoc", "sphinx_gallery", "myst_parser", "sphinx-mathjax-offline")
MISSING = [m for m in DOCS_MODULES if importlib.util.find_spec(m) is None]
#: Pages opened in Chromium, relative to the site's root.
INDEX = "index.html"
GALLERY = "site/gallery/plot_01_bicycle_eigenvalues.html"
API = "site/api/linear.html"
PHYSICS = "site/physics.html"
#: The generated resistance page: its equations are the docstrings' math (``bike_pin.reports.dissipation``).
DISSIPATION = "dissipation.html"
#: Hosts Chromium itself calls in the background (clock, accounts, new-tab data, the component updater of
#: Chromium 156: update.googleapis.com), not the page.
BROWSER_OWN_HOSTS = re.compile(r"(^|\.)(google\.com|googleapis\.com|gvt1\.com|gstatic\.com)$")
#: Every host name resolves to nothing: a page that needed the network would render incomplete.
OFFLINE_FLAGS = ["--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=http://127.0.0.1:9"]

if CHROMIUM is None:
    pytest.skip("the site test needs Chromium (install Debian's 'chromium' or set BIKE_PIN_CHROMIUM)",
                allow_module_level=True)
if MISSING:
    pytest.skip(f"the site test needs the docs extra (pip install -e '.[docs]'): missing {', '.join(MISSING)}",
                allow_module_level=True)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    html = out / "html"
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q",
                           "-d", str(out / "doctrees"), str(ROOT / "docs"), str(html)],
                          capture_output=True, text=True, cwd=ROOT, timeout=900,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, f"make docs failed:\n{proc.stderr[-4000:]}"
    assert "WARNING" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr[-4000:]
    return html


def chromium(url: str, tmp: Path, *args: str) -> subprocess.CompletedProcess:
    profile = tmp / "profile"
    return subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, *OFFLINE_FLAGS, f"--user-data-dir={profile}",
                           "--virtual-time-budget=8000", *args, url],
                          capture_output=True, text=True, timeout=120, cwd=tmp)


def open_page(site: Path, page: str, tmp: Path) -> dict:
    """The page's DOM after its scripts ran, a screenshot, and the URLs of its network log."""
    tmp.mkdir(parents=True, exist_ok=True)
    url = (site / page).as_uri()
    log = tmp / "net.json"
    dom = chromium(url, tmp, "--window-size=1200,1000", f"--log-net-log={log}", "--dump-dom")
    assert dom.returncode == 0, dom.stderr[-2000:]
    png = tmp / "shot.png"
    shot = chromium(url, tmp, "--window-size=1200,1600", f"--screenshot={png}")
    assert shot.returncode == 0 and png.exists(), shot.stderr[-2000:]
    urls = set(re.findall(r'"url":"([^"]+)"', log.read_text())) if log.exists() else set()
    return {"dom": dom.stdout, "png": png, "urls": urls}


def image(path: Path) -> np.ndarray:
    import matplotlib.image

    return np.asarray(matplotlib.image.imread(str(path)))[..., :3]


def assert_not_blank(img: np.ndarray, what: str, min_ink: float = 0.02) -> None:
    ink = np.mean(np.any(img < 0.9, axis=-1))  # share of pixels darker than near-white
    assert ink > min_ink and img.std() > 0.05, f"{what} looks blank (ink {ink:.3f}, std {img.std():.3f})"


def page_requests(urls) -> list:
    return sorted(u for u in urls if urlparse(u).scheme in ("http", "https", "ws", "wss")
                  and not BROWSER_OWN_HOSTS.search(urlparse(u).hostname or ""))


def test_built_site_loads_nothing_from_other_hosts(site):
    remote = re.compile(r"""(?:<(?:script|img|iframe|source|video|audio|embed)\b[^>]*\bsrc|<link\b[^>]*\bhref)"""
                        r"""\s*=\s*["']\s*(?:https?:)?//""", re.I)
    css_remote = re.compile(r"""(?:url\(\s*["']?\s*(?:https?:)?//|@import\s+["']?(?:url\()?\s*["']?(?:https?:)?//)""",
                            re.I)
    bad = []
    for path in site.rglob("*"):
        pattern = {".html": remote, ".css": css_remote}.get(path.suffix)
        if pattern is not None:
            text = path.read_text(errors="replace")
            bad += [f"{path.relative_to(site)}: {m.group(0)}" for m in pattern.finditer(text)]
    assert not bad, "remote resources in the built site:\n" + "\n".join(bad[:20])
    # the replay page of the gallery is embedded whole (self-contained), MathJax is a local copy
    assert (site / "_static" / "mathjax" / "tex-chtml.js").exists()


def test_gallery_runs_every_example_and_embeds_the_replay(site, tmp_path):
    sources = sorted(p.stem for p in (ROOT / "examples" / "gallery").glob("plot_*.py"))
    assert len(sources) >= 5
    for stem in sources:
        text = (site / "site" / "gallery" / f"{stem}.html").read_text()
        assert "sphx-glr-single-img" in text or "<iframe" in text, f"{stem}: no figure or replay on its page"
        # each example downloads as a script and as a notebook
        assert f"{stem}.py" in text and f"{stem}.ipynb" in text, f"{stem}: no downloads"
    page = (site / "site" / "gallery" / "plot_02_propulsion_from_rest.html").read_text()
    frame = re.search(r'<iframe srcdoc="([^"]*)"', page)
    assert frame, "the propulsion example does not embed its replay"
    replay = html.unescape(frame.group(1))
    assert "meshcat" in replay.lower() and not re.search(r"<script[^>]*\bsrc\s*=", replay), \
        "the embedded replay is not self-contained"
    # and, playing in Chromium, the replay asks the network for nothing
    page = open_page(site, "site/gallery/plot_02_propulsion_from_rest.html", tmp_path)
    assert not page_requests(page["urls"]), page_requests(page["urls"])


def test_index_renders_offline(site, tmp_path):
    page = open_page(site, INDEX, tmp_path)
    assert "bike_pin" in page["dom"] and "Getting started" in page["dom"]
    assert_not_blank(image(page["png"]), "the index screenshot")
    assert not page_requests(page["urls"]), page_requests(page["urls"])


def test_gallery_example_shows_its_figure(site, tmp_path):
    page = open_page(site, GALLERY, tmp_path)
    srcs = re.findall(r'<img[^>]*src="([^"]+sphx_glr_plot_01[^"]+_001\.png)"', page["dom"])
    assert srcs, "the example's figure is not on the page"
    figure = (site / GALLERY).parent / srcs[0]
    assert figure.exists(), figure
    assert_not_blank(image(figure), "the example's figure")
    shot = image(page["png"])
    assert_not_blank(shot, "the gallery screenshot")
    # the figure's mode colours (weave blue, capsize red) are drawn in the page as Chromium shows it
    blue = np.mean((shot[..., 2] > 0.8) & (shot[..., 0] < 0.2) & (shot[..., 1] < 0.2))
    red = np.mean((shot[..., 0] > 0.8) & (shot[..., 1] < 0.2) & (shot[..., 2] < 0.2))
    assert blue > 1e-4 and red > 1e-4, f"the figure is not drawn in the page (blue {blue:.2e}, red {red:.2e})"
    assert not page_requests(page["urls"]), page_requests(page["urls"])


def test_api_page_renders_offline(site, tmp_path):
    page = open_page(site, API, tmp_path)
    assert 'id="bike_pin.linear.model.linearize"' in page["dom"]
    assert_not_blank(image(page["png"]), "the API screenshot")
    assert not page_requests(page["urls"]), page_requests(page["urls"])


def test_math_is_rendered_by_the_local_mathjax(site, tmp_path):
    page = open_page(site, PHYSICS, tmp_path)
    # MathJax replaces each \(...\) / \[...\] by an <mjx-container>; unrendered TeX stays as text
    n = page["dom"].count("<mjx-container")
    assert n >= 20, f"{n} rendered formulas on the physics page"
    assert "\\tilde M" not in re.sub(r"<mjx-assistive-mml.*?</mjx-assistive-mml>", "", page["dom"], flags=re.S)
    assert not page_requests(page["urls"]), page_requests(page["urls"])


def test_resistance_equations_are_rendered(site, tmp_path):
    """The generated dissipation page's formulas (MyST math from the docstrings) typeset without error."""
    page = open_page(site, DISSIPATION, tmp_path)
    dom = page["dom"]
    n = dom.count("<mjx-container")
    assert n >= 60, f"{n} rendered formulas on the dissipation page"
    assert "<mjx-merror" not in dom and "data-mjx-error" not in dom, "a formula failed to typeset"
    text = re.sub(r"<mjx-assistive-mml.*?</mjx-assistive-mml>", "", dom, flags=re.S)
    for raw in ("\\varepsilon", "\\tanh", ":math:", ":mod:", "$$"):
        assert raw not in text, f"{raw!r} shows as text on the dissipation page"
    assert not page_requests(page["urls"]), page_requests(page["urls"])
