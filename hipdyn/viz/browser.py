"""Screenshots of the viewer with headless Chromium (tests and CI artefacts).

WebGL in headless Chromium runs on ANGLE → Vulkan → SwiftShader, a CPU
renderer, when started with :data:`CHROMIUM_FLAGS` (API_NOTES.md §5.4;
docs/viewer.md says what each flag does).  Never add ``--use-gl=swiftshader``:
it disables WebGL altogether in current Chromium.

The browser runs in its own process group with a throw-away profile, and the
whole group is killed on every exit path, so no renderer or GPU process
outlives a screenshot.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

from hipdyn.viz.data import ViewerError

log = logging.getLogger("hipdyn")

CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "chromium", "chromium-browser")

#: flags that give WebGL through SwiftShader in headless mode and keep the
#: browser off the network and away from the user's profile
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",                   # required when running as root (CI, containers)
    "--enable-unsafe-swiftshader",    # explicit software WebGL (the silent fallback is deprecated)
    "--use-angle=swiftshader",        # ANGLE on SwiftShader; not --use-gl=swiftshader
    "--hide-scrollbars",
    "--mute-audio",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-extensions",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",        # small /dev/shm in containers
    # resolve no host name at all: pages can reach 127.0.0.1 only
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
)


def find_chromium() -> str | None:
    """Path of a Chromium executable, or None."""
    for name in CHROMIUM_CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    return None


def _kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the browser's whole process group (renderer, GPU, zygote) and reap it."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


_WEBGL_PROBE = """<html><body><pre id="out">no script</pre><script>
var gl = document.createElement("canvas").getContext("webgl2");
var text = "webgl=no";
if (gl) {
  var info = gl.getExtension("WEBGL_debug_renderer_info");
  text = "webgl=yes renderer=" + gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL
                                                      : gl.RENDERER);
}
document.getElementById("out").textContent = text;
</script></body></html>
"""


def _run_chromium(args: list[str], timeout_s: float, chromium: str | None) -> tuple[str, str]:
    """Run headless Chromium with :data:`CHROMIUM_FLAGS` and a throw-away profile.

    Returns
    -------
    stdout, stderr : str
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise ViewerError("no Chromium found; install it (apt-get install -y chromium)")
    with tempfile.TemporaryDirectory(prefix="hipdyn-chromium-") as profile:
        proc = subprocess.Popen([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, start_new_session=True)
        try:
            out, err = proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise ViewerError(f"Chromium did not finish within {timeout_s:g} s "
                              f"({' '.join(args[-1:])})") from None
        finally:
            # the main process may be gone while helpers of its group linger
            _kill_group(proc)
    return out.decode("utf-8", "replace"), err.decode("utf-8", "replace")


def webgl_renderer(timeout_s: float = 30.0, chromium: str | None = None) -> str:
    """The WebGL2 renderer headless Chromium gets with :data:`CHROMIUM_FLAGS`.

    Returns
    -------
    str
        E.g. ``"ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) …)"``;
        ``""`` when the page got no WebGL2 context.
    """
    with tempfile.TemporaryDirectory(prefix="hipdyn-webgl-") as tmp:
        page = Path(tmp) / "probe.html"
        page.write_text(_WEBGL_PROBE, encoding="utf-8")
        out, _ = _run_chromium(["--dump-dom", page.as_uri()], timeout_s, chromium)
    for line in out.splitlines():
        if "webgl=yes renderer=" in line:
            return line.split("renderer=", 1)[1].split("<", 1)[0].strip()
    return ""


def screenshot(url: str, path: str | Path, size: tuple[int, int] = (1024, 768),
               budget_ms: int = 5000, timeout_s: float = 40.0,
               chromium: str | None = None) -> Path:
    """Render ``url`` in headless Chromium and save a PNG.

    Parameters
    ----------
    url : str
        ``http://127.0.0.1:PORT/static/`` or ``file:///…/scene.html``.
    path : path
        Output PNG (exactly ``size`` pixels).
    size : (int, int)
        Window width and height [px].
    budget_ms : int
        Virtual time the page gets before the screenshot [ms] (scene loading
        and the first frames).
    timeout_s : float
        Wall-clock limit [s]; the browser is killed after it.
    chromium : str, optional
        Executable; default :func:`find_chromium`.

    Raises
    ------
    ViewerError
        If Chromium is missing, times out or writes no screenshot.
    """
    path = Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists():
        path.unlink()
    _, err = _run_chromium([f"--window-size={size[0]},{size[1]}",
                            f"--virtual-time-budget={int(budget_ms)}", f"--screenshot={path}",
                            url], timeout_s, chromium)
    if not path.is_file():
        tail = err.strip().splitlines()[-5:]
        raise ViewerError(f"Chromium wrote no screenshot of {url}: " + " | ".join(tail))
    log.info("screenshot of %s in %s", url, path)
    return path
