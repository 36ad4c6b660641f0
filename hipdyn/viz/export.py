"""Self-contained static HTML of the scene, built without any server.

meshcat's ``static_html()`` asks a running server for its scene tree.  Here
the drawing commands go instead to :class:`SceneRecorder`, which keeps the
same tree with meshcat's own bridge code (``handle_zmq``) but no sockets, so
an export opens no port and leaves no process behind.  The HTML is meshcat's:
the viewer JavaScript inlined and every command as a base64 ``data:`` URL,
so the file opens offline from ``file://``.
"""

from __future__ import annotations

import logging
from pathlib import Path

from hipdyn.atomic import write_text_atomic
from hipdyn.results import Results
from hipdyn.viz._meshcat import SceneTree, Visualizer, ZMQWebSocketBridge
from hipdyn.viz.data import load_view_data
from hipdyn.viz.scene import SceneInfo, SceneOptions, draw_scene

log = logging.getLogger("hipdyn")


class _Reply:
    """Stands in for the bridge's ZMQ reply socket: keeps the last reply."""

    def __init__(self):
        self.last = b""

    def send(self, data: bytes) -> None:
        self.last = data


class SceneRecorder(ZMQWebSocketBridge):
    """A meshcat window that records the scene in memory.

    Implements the two window verbs :class:`meshcat.Visualizer` uses for
    drawing (``send`` and ``get_scene``) on top of the bridge's scene-tree
    bookkeeping; ``__init__`` deliberately skips the bridge's, which would
    bind a ZMQ socket and an HTTP port.
    """

    def __init__(self):
        self.websocket_pool = set()
        self.tree = SceneTree()
        self.zmq_socket = _Reply()

    def send(self, command) -> None:
        import umsgpack

        data = command.lower()
        self.handle_zmq([data["type"].encode("utf-8"), data["path"].encode("utf-8"),
                         umsgpack.packb(data)])

    def get_scene(self) -> str:
        self.handle_zmq([b"get_scene"])
        return self.zmq_socket.last.decode("utf-8")


def offline_visualizer() -> Visualizer:
    """A meshcat Visualizer drawing into a :class:`SceneRecorder`."""
    return Visualizer(window=SceneRecorder())


def scene_html(source: str | Path | Results,
               options: SceneOptions | None = None) -> tuple[str, SceneInfo]:
    """The static HTML of a result directory's scene.

    Returns
    -------
    html : str
    info : SceneInfo
    """
    vis = offline_visualizer()
    info = draw_scene(vis, load_view_data(source), options or SceneOptions())
    return vis.static_html(), info


def export_html(source: str | Path | Results, path: str | Path,
                options: SceneOptions | None = None) -> Path:
    """Write the scene as one self-contained HTML file, atomically.

    Parameters
    ----------
    source : path or Results
        Result directory.
    path : path
        Output file (typically ``scene.html``); parent folders are created.
    options : SceneOptions, optional

    Returns
    -------
    Path
        ``path``.
    """
    html, _ = scene_html(source, options)
    path = Path(path)
    write_text_atomic(path, html)
    log.info("scene written to %s (%.1f MB)", path, len(html) / 1e6)
    return path
