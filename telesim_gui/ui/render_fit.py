"""Each twin view is drawn at its widget's aspect, so the picture fills it with nothing cut.

A 640×480 picture in a wide area was letterboxed (or, scaled to cover, lost its sides). When a
view's size settles (TwinView.render_size_wanted) the renderer is asked for pictures of the same
number of pixels at the new aspect — the same cost per frame, so the frame rate stays. A preset
view is framed again for the new aspect (a narrower picture needs the camera further back); a
view the experimenter moved with the mouse is left as it is.
"""

from __future__ import annotations

from telesim_gui.render import camera

SECOND_PRESET = "birds-eye"  # the second view's own preset (the study's view from above)


def fit_main(window, width: int, height: int) -> None:
    r = window.renderer
    if r is None or window.session is None or (width, height) == tuple(r.size):
        return
    name = window.view_box.currentText()
    framed = r.camera() == camera.preset(window.session.profile, name, r.size[0] / r.size[1])
    r.resize(width, height)
    if framed:
        window.set_view(name)


def fit_second(window, width: int, height: int) -> None:
    r = window.renderer
    if r is None or window.session is None or not r.second_view_enabled:
        return
    stats = r.stats("second")
    old = (stats["width"], stats["height"])
    if old == (width, height) or 0 in old:
        return
    profile = window.session.profile
    framed = r.camera("second") == camera.preset(profile, SECOND_PRESET, old[0] / old[1])
    view = camera.preset(profile, SECOND_PRESET, width / height) if framed else None
    r.enable_second_view(width, height, view)
