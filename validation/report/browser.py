"""Check a report page in a real browser (headless Chromium) and validate its images offline.

:func:`check_in_browser` loads a copy of the page with a small probe script that
counts ``<img>`` elements that failed to decode (``naturalWidth == 0``) and writes the
counts into the DOM, which Chromium dumps; optionally it also takes a screenshot.
:func:`check_images` decodes every embedded image in Python (no browser needed).
"""

import base64
import io
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from PIL import Image

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")

#: Flags for a quiet, offline, sandbox-free headless run (CI containers run as root).
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars", "--virtual-time-budget=10000",
)

_PROBE = """<script>
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !i.complete || i.naturalWidth === 0; }).length;
  var p = document.createElement("pre");
  p.id = "hcdamp-probe";
  p.textContent = "images=" + imgs.length + " broken=" + broken;
  document.body.appendChild(p);
});
</script>"""

_IMG_SRC = re.compile(r'<img\b[^>]*\bsrc="([^"]*)"', re.I)


def chromium_path():
    """Return the Chromium executable on PATH, or None."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def check_images(html):
    """Decode every ``<img>`` of a page; return ``(n_images, problems)``.

    Parameters
    ----------
    html : str
        The page.

    Returns
    -------
    n_images : int
    problems : list of str
        One message per image that is not an inline ``data:image/png;base64`` URI that
        decodes to a non-empty PNG.
    """
    problems = []
    srcs = _IMG_SRC.findall(html)
    for k, src in enumerate(srcs, start=1):
        prefix = "data:image/png;base64,"
        if not src.startswith(prefix):
            problems.append(f"image {k} is not an inline PNG: {src[:40]!r}")
            continue
        try:
            im = Image.open(io.BytesIO(base64.b64decode(src[len(prefix):], validate=True)))
            im.load()
        except Exception as exc:  # any decoder failure is a broken image
            problems.append(f"image {k} does not decode: {exc}")
            continue
        if min(im.size) < 50:
            problems.append(f"image {k} is only {im.size[0]}x{im.size[1]} px")
    return len(srcs), problems


def check_in_browser(html_path, screenshot=None, window=(1280, 2000), timeout=120):
    """Render a page with headless Chromium and count its images and broken images.

    Parameters
    ----------
    html_path : str or os.PathLike
        The page.
    screenshot : str or os.PathLike, optional
        Also write a PNG screenshot here (a separate Chromium run).
    window : tuple of int
        Window size, px.
    timeout : float
        Seconds per Chromium run.

    Returns
    -------
    dict
        ``images`` and ``broken`` (ints) as the browser saw them.

    Raises
    ------
    RuntimeError
        If Chromium is not installed or its output has no probe result.
    """
    exe = chromium_path()
    if exe is None:
        raise RuntimeError("Chromium is not installed (apt-get install chromium)")
    page = Path(html_path).read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory(prefix="hcdamp-chromium-") as tmp:
        probe = Path(tmp) / "probe.html"
        probe.write_text(page.replace("</body>", _PROBE + "</body>"), encoding="utf-8")
        base = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={tmp}/profile", f"--window-size={window[0]},{window[1]}"]
        env = dict(os.environ, HOME=tmp)
        out = subprocess.run([*base, "--dump-dom", probe.as_uri()], capture_output=True, text=True,
                             timeout=timeout, env=env)
        match = re.search(r"images=(\d+) broken=(\d+)", out.stdout)
        if not match:
            raise RuntimeError(f"Chromium gave no probe result (status {out.returncode}): {out.stderr[-300:]}")
        if screenshot is not None:
            subprocess.run([*base, f"--screenshot={Path(screenshot).resolve()}", Path(html_path).resolve().as_uri()],
                           capture_output=True, timeout=timeout, env=env, check=True)
    return {"images": int(match.group(1)), "broken": int(match.group(2))}
