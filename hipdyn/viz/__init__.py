"""Browser 3D inspection and wear maps of hipdyn result directories.

Public API (imported on first use, so ``import hipdyn.viz`` stays cheap):

- :func:`view` — live Meshcat viewer on 127.0.0.1 (returns a :class:`LiveViewer`)
- :func:`export_html` — self-contained static HTML scene
- :func:`wear_maps_figure`, :func:`save_wear_maps` — equal-area PNG wear maps
- :class:`SceneOptions` — colormap, explode distance, exaggeration factors …
- :func:`load_view_data`, :class:`ViewerError`
- :func:`screenshot`, :func:`webgl_renderer` — headless Chromium (tests, CI artefacts)

See docs/viewer.md.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "view": "server", "LiveViewer": "server",
    "export_html": "export", "scene_html": "export",
    "wear_maps_figure": "maps", "save_wear_maps": "maps",
    "SceneOptions": "options", "SceneInfo": "scene", "draw_scene": "scene",
    "load_view_data": "data", "ViewData": "data", "ViewerError": "data",
    "screenshot": "browser", "find_chromium": "browser", "webgl_renderer": "browser",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'hipdyn.viz' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"hipdyn.viz.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
