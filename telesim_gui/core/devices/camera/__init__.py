"""Cameras (docs/cameras.md): the Camera base a camera driver derives from — capture on a
thread of its own, only the newest frame kept, state and counts in status() — and the built-in
OpenCV driver behind `camera:0`, `camera:name=…`, `camera:rtsp://…`, `camera:http://…` and
`camera:file=PATH` (a video file: the simulated camera). Importing this package never imports
OpenCV; a camera does so when it connects."""

from telesim_gui.core.devices.camera.camera import Camera
from telesim_gui.core.devices.camera.frame import CameraFrame, CameraStatus
from telesim_gui.core.devices.camera.opencv_camera import OpenCVCamera
from telesim_gui.core.devices.camera.reader import CameraLost, FrameReader

__all__ = ["Camera", "CameraFrame", "CameraLost", "CameraStatus", "FrameReader", "OpenCVCamera"]
