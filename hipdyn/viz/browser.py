"""Screenshots of the viewer with headless Chromium (tests and CI artefacts).

WebGL in headless Chromium runs on ANGLE → Vulkan → SwiftShader, a CPU
renderer, when started with :data:`CHROMIUM_FLAGS` (docs/viewer.md says what
each flag does).  Never add ``--use-gl=swiftshader``:
it disables WebGL altogether in current Chromium.

Chromium is driven over the DevTools protocol (its WebSocket on 127.0.0.1,
through tornado's client), not with ``--screenshot``: that flag shoots after
a virtual-time budget, which is either too short for a large scene (the
picture is taken before the scene arrives, or Chromium hangs: seen here with
budgets under ~3 s on a 5 MB scene) or costs seconds of rendering.  Over
DevTools the page is loaded at an exact viewport size, a JavaScript readiness
condition is polled (:data:`hipdyn.viz.scene.SCENE_READY_JS` for a hipdyn
scene), two frames are awaited, and the PNG is captured.

The browser runs in its own process group with a throw-away profile, and the
whole group is killed on every exit path, so no renderer or GPU process
outlives a screenshot.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import itertools
import json
import logging
import os
import shutil
import signal
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

from hipdyn.atomic import write_bytes_atomic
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
    "--remote-debugging-address=127.0.0.1",
    "--remote-debugging-port=0",      # a free port, written to <profile>/DevToolsActivePort
)

DOCUMENT_READY_JS = 'document.readyState === "complete"'
#: resolves after two animation frames: one render has happened after the check
_TWO_FRAMES_JS = ("new Promise(done => requestAnimationFrame("
                  "() => requestAnimationFrame(() => done(true))))")
_WEBGL_JS = """(() => {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) return "";
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  return String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
})()"""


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


class HeadlessChromium:
    """One headless Chromium, driven over DevTools; a context manager.

    Parameters
    ----------
    size : (int, int)
        Viewport width and height [px]; screenshots have exactly this size.
    timeout_s : float
        Limit for starting and for every wait [s].
    chromium : str, optional
        Executable; default :func:`find_chromium`.

    Raises
    ------
    ViewerError
        If Chromium is missing, does not start, or a wait times out.
    """

    def __init__(self, size: tuple[int, int] = (1024, 768), timeout_s: float = 30.0,
                 chromium: str | None = None):
        self.exe = chromium or find_chromium()
        if self.exe is None:
            raise ViewerError("no Chromium found; install it (apt-get install -y chromium)")
        self.size, self.timeout_s = (int(size[0]), int(size[1])), float(timeout_s)
        self._proc = self._profile = self._conn = None
        self._loop = asyncio.new_event_loop()
        self._ids = itertools.count(1)

    # -- life cycle ------------------------------------------------------------------------

    def __enter__(self) -> HeadlessChromium:
        try:
            self._start()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _start(self) -> None:
        self._profile = tempfile.TemporaryDirectory(prefix="hipdyn-chromium-")
        self._proc = subprocess.Popen(
            [self.exe, *CHROMIUM_FLAGS, f"--user-data-dir={self._profile.name}",
             f"--window-size={self.size[0]},{self.size[1]}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True)
        port_file = Path(self._profile.name) / "DevToolsActivePort"
        deadline = time.monotonic() + self.timeout_s
        while not (port_file.is_file() and port_file.read_text().count("\n") >= 1):
            if self._proc.poll() is not None:
                raise ViewerError(f"Chromium exited at start (code {self._proc.returncode})")
            if time.monotonic() > deadline:
                raise ViewerError(f"Chromium did not start within {self.timeout_s:g} s")
            time.sleep(0.05)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10) as r:
            targets = json.load(r)
        page = next(t for t in targets if t.get("type") == "page")
        self._run(self._connect(page["webSocketDebuggerUrl"]))
        self.call("Emulation.setDeviceMetricsOverride", width=self.size[0],
                  height=self.size[1], deviceScaleFactor=1, mobile=False)

    def close(self) -> None:
        """Disconnect, kill the browser's process group, delete the profile (idempotent)."""
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._proc is not None:
            _kill_group(self._proc)
            self._proc = None
        if self._profile is not None:
            self._profile.cleanup()
            self._profile = None
        if not self._loop.is_closed():
            self._loop.close()

    # -- DevTools --------------------------------------------------------------------------

    def _run(self, coro):
        try:
            return self._loop.run_until_complete(asyncio.wait_for(coro, self.timeout_s))
        except TimeoutError:
            raise ViewerError(f"Chromium did not answer within {self.timeout_s:g} s") from None

    async def _connect(self, ws_url: str) -> None:
        from tornado.websocket import websocket_connect

        self._conn = await websocket_connect(ws_url, max_message_size=256 << 20)

    async def _call(self, method: str, params: dict) -> dict:
        call_id = next(self._ids)
        await self._conn.write_message(json.dumps({"id": call_id, "method": method,
                                                   "params": params}))
        while True:
            message = await self._conn.read_message()
            if message is None:
                raise ViewerError("Chromium closed the DevTools connection")
            reply = json.loads(message)
            if reply.get("id") == call_id:  # anything else is an event nobody asked for
                if "error" in reply:
                    raise ViewerError(f"DevTools {method}: {reply['error'].get('message')}")
                return reply.get("result", {})

    def call(self, method: str, **params) -> dict:
        """One DevTools command; returns its result."""
        return self._run(self._call(method, params))

    def evaluate(self, expression: str, await_promise: bool = False):
        """Value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True,
                           awaitPromise=await_promise)
        if "exceptionDetails" in result:
            raise ViewerError(f"JavaScript error: {result['exceptionDetails'].get('text')}")
        return result.get("result", {}).get("value")

    def open(self, url: str, ready_js: str = DOCUMENT_READY_JS) -> None:
        """Load ``url`` and wait until ``ready_js`` is true and a frame has been drawn."""
        self.call("Page.navigate", url=url)
        deadline = time.monotonic() + self.timeout_s
        while self.evaluate(ready_js) is not True:
            if time.monotonic() > deadline:
                raise ViewerError(f"{url} was not ready within {self.timeout_s:g} s "
                                  f"({ready_js[:60]}…)")
            time.sleep(0.05)
        self.evaluate(_TWO_FRAMES_JS, await_promise=True)

    def capture_png(self) -> bytes:
        """A PNG of the viewport."""
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])


def webgl_renderer(timeout_s: float = 30.0, chromium: str | None = None) -> str:
    """The WebGL2 renderer headless Chromium gets with :data:`CHROMIUM_FLAGS`.

    Returns
    -------
    str
        E.g. ``"ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) …)"``;
        ``""`` when a page gets no WebGL2 context.
    """
    with HeadlessChromium(size=(64, 64), timeout_s=timeout_s, chromium=chromium) as browser:
        return browser.evaluate(_WEBGL_JS) or ""


def screenshot(url: str, path: str | Path, size: tuple[int, int] = (1024, 768),
               ready_js: str = DOCUMENT_READY_JS, timeout_s: float = 30.0,
               chromium: str | None = None) -> Path:
    """Render ``url`` in headless Chromium and save a PNG (atomically).

    Parameters
    ----------
    url : str
        ``http://127.0.0.1:PORT/static/`` or ``file:///…/scene.html``.
    path : path
        Output PNG (exactly ``size`` pixels).
    size : (int, int)
        Viewport width and height [px].
    ready_js : str
        JavaScript expression that is true once the page shows what is wanted;
        for a hipdyn scene :data:`hipdyn.viz.scene.SCENE_READY_JS` (scene
        received, colour-bar texture loaded).
    timeout_s : float
        Limit for starting Chromium and for each wait [s].
    chromium : str, optional
        Executable; default :func:`find_chromium`.

    Raises
    ------
    ViewerError
        If Chromium is missing or the page is not ready in time.
    """
    with HeadlessChromium(size=size, timeout_s=timeout_s, chromium=chromium) as browser:
        browser.open(url, ready_js)
        png = browser.capture_png()
    path = Path(path)
    write_bytes_atomic(path, png)
    log.info("screenshot of %s in %s", url, path)
    return path
