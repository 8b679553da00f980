"""Camera specs: every form reads as the camera it names, a URL survives the spec grammar whole
(its ':' and its own ?query), the form writes specs that read back, and each mistake — an
unknown index, an empty or unmatched name, a bad URL, a missing file, an option that does not
apply, no OpenCV — is refused with one message naming it."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from telesim_gui.core.devices import driver, registry
from telesim_gui.core.devices.camera import OpenCVCamera, v4l2_devices
from telesim_gui.core.devices.camera.spec import parse_source
from telesim_gui.core.devices.driver import DriverContext

CONTEXT = DriverContext(None)


@pytest.fixture(autouse=True)
def fresh_registry():
    registry._cache.clear()
    yield
    registry._cache.clear()


def values(**given):
    return {"source": "0", "width": None, "height": None, "fps": None, "exposure": None, **given}


@pytest.mark.parametrize(("spec", "expected"), [
    ("camera", values()),
    ("camera:0", values()),
    ("camera:2?width=1280&height=720&fps=30&exposure=150", values(source="2", width=1280, height=720,
                                                                  fps=30.0, exposure=150.0)),
    ("camera:/dev/video4?fps=15", values(source="/dev/video4", fps=15.0)),
    ("camera:name=HD Pro Webcam C920?width=640", values(source="name=HD Pro Webcam C920", width=640)),
    ("camera:file=/data/run 1/task.avi", values(source="file=/data/run 1/task.avi")),
    # URLs, whole: the scheme's ':', a port's, a user's password, IPv6, their own query.
    ("camera:rtsp://192.0.2.7:8554/live/ch0", values(source="rtsp://192.0.2.7:8554/live/ch0")),
    ("camera:rtsp://admin:pa:ss@192.0.2.7/stream1", values(source="rtsp://admin:pa:ss@192.0.2.7/stream1")),
    ("camera:http://[::1]:8080/video.mjpg", values(source="http://[::1]:8080/video.mjpg")),
    ("camera:http://cam.lab/videostream.cgi?user=admin&pwd=x&resolution=32",
     values(source="http://cam.lab/videostream.cgi?user=admin&pwd=x&resolution=32")),
    ("camera:https://cam.lab/axis-cgi/mjpg/video.cgi?fps=15", values(source="https://cam.lab/axis-cgi/mjpg/video.cgi?fps=15")),
])
def test_each_form_reads_as_the_camera_it_names(spec, expected):
    assert OpenCVCamera.parse_spec(spec) == expected
    camera = registry.open_driver("camera", spec, CONTEXT)
    assert isinstance(camera, OpenCVCamera) and camera.status().state == "disconnected"
    again = OpenCVCamera.format_spec(expected)  # what the Connection panel's form writes
    assert OpenCVCamera.parse_spec(again) == expected, again


@pytest.mark.parametrize(("text", "kind", "value"), [
    ("0", "index", 0), ("12", "index", 12), ("/dev/video3", "device", "/dev/video3"),
    ("name= C920 ", "name", "C920"), ("NAME=Integrated", "name", "Integrated"),
    ("file=~/task.avi", "file", str(Path("~/task.avi").expanduser())),
    ("rtsp://h/s", "stream", "rtsp://h/s"), ("HTTP://h:81/v", "stream", "HTTP://h:81/v"),
])
def test_the_arg_says_which_kind_of_camera(text, kind, value):
    source = parse_source(text)
    assert (source.kind, source.value) == (kind, value)
    assert source.local == (kind in ("index", "device", "name"))


@pytest.mark.parametrize(("spec", "problem"), [
    ("camera:", None),  # no ARG: the first camera
    ("camera:name=", "the name is empty"),
    ("camera:name=  ", "the name is empty"),
    ("camera:file=", "the file's path is empty"),
    ("camera:-1", "a camera's index counts from 0"),
    ("camera:webcam", "not a camera spec; give an index (camera:0)"),
    ("camera:http://", "the URL has no host"),
    ("camera:http://:8080/v", "the URL has no host"),
    ("camera:http://cam:99999/v", "not a URL"),
    ("camera:http://cam:port/v", "not a URL"),
    ("camera:ftp://cam/v", "ftp:// is not a stream this driver opens"),
    ("camera:0?width=0", "width 0 is not a size in pixels"),
    ("camera:0?height=99999", "height 99999 is not a size in pixels"),
    ("camera:0?fps=0", "fps 0.0 is not a frame rate"),
    ("camera:0?width=wide", "width: 'wide' is not a whole number"),
    ("camera:0?exposure=inf", "exposure: 'inf' is not a finite number"),
    ("camera:0?zoom=2", "unknown option 'zoom'"),
    ("camera:file=/v.avi?width=640", "width does not apply to a video file"),
    ("camera:file=/v.avi?fps=10", "fps does not apply to a video file"),
    ("camera://cam/v", "camera takes no host"),
])
def test_a_bad_spec_is_refused_with_one_message_naming_what_is_wrong(spec, problem):
    if problem is None:
        assert registry.open_driver("camera", spec, CONTEXT).parameters()["source"] == "0"
        return
    with pytest.raises(ValueError, match=re.escape(problem)) as refused:
        registry.open_driver("camera", spec, CONTEXT)
    message = str(refused.value)
    assert "Traceback" not in message and "\n" not in message, message


def test_options_for_a_stream_or_a_file_are_refused_by_the_form_too():
    for source, word in (("http://cam/v.mjpg", "network stream"), ("file=/v.avi", "video file")):
        with pytest.raises(ValueError, match=f"width does not apply to a {word}"):
            OpenCVCamera.format_spec(values(source=source, width=640))
    camera = OpenCVCamera("0")
    with pytest.raises(ValueError, match="width does not apply to a video file"):
        camera.configure(source="file=/v.avi", width=640)
    camera.configure(source="file=/v.avi", width=None)
    assert camera.simulated and camera.name == "camera:file=/v.avi"


def test_the_registry_knows_the_camera_kind():
    entry = registry.find("camera", "camera:0")
    assert entry.cls is OpenCVCamera and entry.unavailable is None
    assert [e.scheme for e in registry.drivers("camera")] == ["camera"]
    with pytest.raises(ValueError, match=r"'kinect:0' is not a camera this build has \(known: camera\)"):
        registry.open_driver("camera", "kinect:0", CONTEXT)


def test_without_opencv_it_is_unavailable_saying_what_to_install(monkeypatch):
    monkeypatch.setattr(driver, "_find_spec", lambda name: None if name == "cv2" else object())
    entry = registry.find("camera", "camera:0")
    assert entry.cls is OpenCVCamera  # listing never imports OpenCV
    assert entry.unavailable == "needs the Python package cv2 (pip install opencv-python-headless)"
    with pytest.raises(ValueError, match=r"unavailable: needs the Python package cv2 \(pip install opencv"):
        registry.open_driver("camera", "camera:0", CONTEXT)


def test_without_opencv_connect_says_so_in_one_line(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "cv2", None)  # `import cv2` now fails as if not installed
    camera = OpenCVCamera(f"file={tmp_path / 'v.avi'}")
    with pytest.raises(ConnectionError, match=r"need OpenCV, which is not installed: pip install opencv-python-headless"):
        camera.connect()
    assert camera.status().state == "error" and "opencv-python-headless" in camera.status().last_error


# --- what is not there: said at connect(), with what is --------------------------------------------

def sysfs(root: Path, cameras: dict[int, tuple[str, int]]) -> Path:
    """A stand-in for /sys/class/video4linux (this machine has no camera): videoN/name, index."""
    for number, (name, index) in cameras.items():
        node = root / f"video{number}"
        node.mkdir(parents=True)
        (node / "name").write_text(name + "\n")
        (node / "index").write_text(f"{index}\n")
    return root


def test_names_match_the_picture_node_of_the_camera_that_has_them(tmp_path):
    root = sysfs(tmp_path, {0: ("Integrated Camera", 0), 1: ("Integrated Camera", 1),
                            3: ("HD Pro Webcam C920", 1), 2: ("HD Pro Webcam C920", 0)})
    devices = v4l2_devices.video_devices(root)
    assert [d.number for d in devices] == [0, 1, 2, 3]
    assert [d.node for d in v4l2_devices.find_by_name("c920", devices)] == ["/dev/video2", "/dev/video3"]
    assert v4l2_devices.find_by_name("logitech", devices) == []
    assert v4l2_devices.describe(devices) == "0 'Integrated Camera', 2 'HD Pro Webcam C920'"
    assert v4l2_devices.video_devices(tmp_path / "absent") == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="V4L2 device nodes are Linux's")
def test_a_camera_that_is_not_there_is_named_with_those_that_are(monkeypatch, tmp_path):
    pytest.importorskip("cv2")
    monkeypatch.setattr(v4l2_devices, "SYSFS", sysfs(tmp_path, {97: ("HD Pro Webcam C920", 0)}))
    if Path("/dev/video97").exists():
        pytest.skip("this machine has a /dev/video97")
    cases = {
        "camera:98": "camera:98: no such camera (/dev/video98 is not there; cameras here: 97 'HD Pro Webcam C920')",
        "camera:/dev/video98": "camera:/dev/video98: no such camera (/dev/video98 is not there",
        "camera:name=Logitech": "camera:name=Logitech: no camera's name contains 'Logitech' (cameras here: 97 'HD Pro Webcam C920')",
        # The stand-in lists a camera whose node this machine has not: found by name, not there.
        "camera:name=c920": "camera:name=c920: /dev/video97 is not there",
    }
    for spec, problem in cases.items():
        camera = registry.open_driver("camera", spec, CONTEXT)
        with pytest.raises(ConnectionError) as failed:
            camera.connect()
        assert str(failed.value).startswith(problem), str(failed.value)
        assert camera.status().state == "error" and camera.status().last_error == str(failed.value)
        camera.close()


def test_a_missing_or_unreadable_file_is_said_at_connect(tmp_path):
    pytest.importorskip("cv2")
    (tmp_path / "notes.avi").write_text("not a video")
    cases = {f"file={tmp_path / 'absent.avi'}": "no such file", f"file={tmp_path}": "is a folder, not a video file",
             f"file={tmp_path / 'notes.avi'}": "is not a video OpenCV can read"}
    for source, problem in cases.items():
        camera = OpenCVCamera(source)
        with pytest.raises(ConnectionError, match=re.escape(problem)):
            camera.connect()
        assert problem in camera.status().last_error
        camera.close()
