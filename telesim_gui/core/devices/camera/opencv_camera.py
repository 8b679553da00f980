"""`camera:…` — a USB camera, a network stream or a video file, through OpenCV (docs/cameras.md).

One driver for the three, because OpenCV opens all three through one VideoCapture
(opencv_reader.py says why OpenCV). A video file is the simulated camera: it plays looped at
its own frame rate, and the camera says it is simulated (`simulated`, status().simulated).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from telesim_gui.core.devices.camera import opencv_open
from telesim_gui.core.devices.camera.camera import Camera
from telesim_gui.core.devices.camera.opencv_reader import INSTALL_HINT, load_cv2
from telesim_gui.core.devices.camera.reader import FrameReader
from telesim_gui.core.devices.camera.spec import OPTIONS, check_options, is_url, parse_source
from telesim_gui.core.devices.driver import Param, split_scheme
from telesim_gui.core.devices.driver import format_spec as driver_format_spec

SOURCE_HELP = ("which camera: an index (0), a device (/dev/video0), name=PART OF ITS NAME, "
               "file=PATH (a video file, looped: the simulated camera), or a stream URL "
               "(rtsp://…, http://… MJPEG), taken whole")


class OpenCVCamera(Camera):
    SCHEME, TITLE = "camera", "Camera (USB, network stream or video file)"
    REQUIRES = ("cv2",)
    INSTALL_HINT = INSTALL_HINT
    PARAMS = (
        Param("source", default="0", where="arg", help=SOURCE_HELP),
        Param("width", int, None, help="width asked of a local camera, pixels (it gives its nearest mode)"),
        Param("height", int, None, help="height asked of a local camera, pixels"),
        Param("fps", float, None, help="frame rate asked of a local camera"),
        Param("exposure", float, None, help="exposure of a local camera in its own units (Linux: "
                                            "100 µs steps); turns its auto exposure off"),
    )

    def __init__(self, source: str = "0", width: int | None = None, height: int | None = None,
                 fps: float | None = None, exposure: float | None = None):
        self._source = parse_source(source)  # a typo fails here, when the spec is read
        check_options(self._source, {"width": width, "height": height, "fps": fps, "exposure": exposure})
        super().__init__(self._source.label)
        self.source, self.width, self.height, self.fps, self.exposure = source, width, height, fps, exposure

    @classmethod
    def parse_spec(cls, spec: str) -> dict[str, Any]:
        # A stream's URL is taken whole, its ':' and its own ?query included: the generic grammar
        # would read the URL's query as this driver's options.
        head = spec.strip()
        if split_scheme(head) == cls.SCHEME and head[len(cls.SCHEME):].startswith(":"):
            rest = head[len(cls.SCHEME) + 1:]
            if is_url(rest):
                return {p.name: p.default for p in cls.PARAMS} | {"source": rest.strip()}
        return super().parse_spec(spec)

    @classmethod
    def format_spec(cls, values: Mapping[str, Any]) -> str:
        """The spec for `values` (the panel's form); ValueError for an option the camera does
        not take, so the form says so rather than writing a spec that reads back otherwise."""
        converted = {p.name: p.convert(values.get(p.name)) for p in cls.PARAMS}
        check_options(parse_source(converted["source"]), converted)
        return driver_format_spec(cls, converted)

    def configure(self, **values: Any) -> None:
        merged = {**self.parameters(), **values}
        type(self)(**{p.name: p.convert(merged.get(p.name)) for p in self.PARAMS})  # checks them all
        super().configure(**values)
        self._source = parse_source(self.source)
        self.name = self._source.label

    @property
    def simulated(self) -> bool:
        return self._source.kind == "file"

    def _open(self, count: Callable[[str], None]) -> FrameReader:
        cv2 = load_cv2()
        if self._source.kind == "file":
            return opencv_open.open_file(cv2, self._source, count)
        if self._source.kind == "stream":
            return opencv_open.open_stream(cv2, self._source)
        return opencv_open.open_local(cv2, self._source, {k: getattr(self, k) for k in OPTIONS})
