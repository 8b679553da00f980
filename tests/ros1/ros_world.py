"""A real ROS 1 on loopback for the tests beside this file: Debian's rosmaster, rosbridge_suite's
rosbridge_websocket from a source folder, and rospy nodes (nodes/), each a process of its own run
with the system's python3 (ROS 1's Python is the distribution's, not this venv's).

What it needs, and what the tests say when it is missing (they skip with that sentence):
- Debian's ROS 1: apt-get install ros-core python3-rospy python3-genpy python3-std-msgs
  python3-geometry-msgs python3-sensor-msgs python3-rosgraph-msgs
- rosbridge_suite's ROS 1 source, tag 0.11.17, in TELESIM_ROSBRIDGE_SRC (it is not packaged);
  its server needs python3-tornado python3-autobahn python3-twisted python3-bson.
TELESIM_ROS_PYTHON names another interpreter for the ROS side (default /usr/bin/python3).
"""

from __future__ import annotations

import functools
import os
import shutil
import signal
import socket
import subprocess
import time
from pathlib import Path

NODES = Path(__file__).parent / "nodes"
SRC_VARIABLE = "TELESIM_ROSBRIDGE_SRC"
HOW_TO_GET = (f"set {SRC_VARIABLE} to a rosbridge_suite (ROS 1) source folder, tag 0.11.17: "
              "git clone -b 0.11.17 https://github.com/RobotWebTools/rosbridge_suite "
              "(its server needs python3-tornado python3-autobahn python3-twisted python3-bson)")
DEBIAN_ROS = ("apt-get install ros-core python3-rospy python3-genpy python3-std-msgs "
              "python3-geometry-msgs python3-sensor-msgs python3-rosgraph-msgs "
              "python3-tornado python3-autobahn python3-twisted python3-bson")
ROS_MODULES = ("rospy", "genpy", "std_msgs.msg", "geometry_msgs.msg", "sensor_msgs.msg",
               "rosgraph_msgs.msg", "twisted", "autobahn", "tornado", "bson")
START_TIMEOUT_S = 30.0  # a loaded 2-core machine: rosbridge takes ~1.5 s idle


def ros_python() -> str:
    return os.environ.get("TELESIM_ROS_PYTHON", "/usr/bin/python3")


@functools.cache
def missing() -> str | None:
    """Why the real ROS 1 cannot run here (the skip reason), or None."""
    src = os.environ.get(SRC_VARIABLE)
    if not src:
        return HOW_TO_GET
    script = Path(src) / "rosbridge_server" / "scripts" / "rosbridge_websocket.py"
    if not script.is_file():
        return f"{SRC_VARIABLE}={src} has no rosbridge_server/scripts/rosbridge_websocket.py; {HOW_TO_GET}"
    if shutil.which("rosmaster") is None or not Path(ros_python()).exists():
        return f"no ROS 1 master here (rosmaster); {DEBIAN_ROS}"
    probe = subprocess.run([ros_python(), "-c", "import " + ", ".join(ROS_MODULES)],
                           capture_output=True, text=True, timeout=60)
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ["?"])[-1]
        return f"{ros_python()} cannot import ROS 1's Python ({last}); {DEBIAN_ROS}"
    return None


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wait_for_port(port: int, process: subprocess.Popen, timeout: float = START_TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"{process.args[1]} exited with {process.returncode}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return
        except OSError:
            time.sleep(0.1)
    raise RuntimeError(f"nothing listened on port {port} within {timeout:g} s")


class RosWorld:
    """rosmaster + rosbridge_websocket + nodes, all on 127.0.0.1; every process ended by its id."""

    def __init__(self, work: Path) -> None:
        self.src = Path(os.environ[SRC_VARIABLE])
        self.work = work
        self.master_port, self.bridge_port = free_port(), free_port()
        self._processes: dict[str, subprocess.Popen] = {}
        prepared = work / "prepared"
        subprocess.run([ros_python(), str(NODES / "prepare_rosbridge.py"), str(self.src), str(prepared)],
                       check=True, timeout=120)
        python_path = [prepared / "python", self.src / "rosbridge_library" / "src",
                       self.src / "rosbridge_server" / "src"]
        self.env = {**os.environ,
                    "ROS_MASTER_URI": f"http://127.0.0.1:{self.master_port}", "ROS_HOSTNAME": "127.0.0.1",
                    "ROS_HOME": str(work / "ros_home"), "ROS_LOG_DIR": str(work / "ros_log"),
                    "ROS_PACKAGE_PATH": str(prepared / "packages"),
                    "PYTHONPATH": os.pathsep.join(str(p) for p in python_path), "PYTHONUNBUFFERED": "1"}
        self.env.pop("VIRTUAL_ENV", None)

    def _start(self, name: str, args: list[str]) -> subprocess.Popen:
        log = open(self.work / f"{name}.log", "ab")  # noqa: SIM115 - the process holds it
        process = subprocess.Popen(args, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, start_new_session=True)
        log.close()
        self._processes[name] = process
        return process

    def log(self, name: str) -> str:
        path = self.work / f"{name}.log"
        return path.read_text(errors="replace") if path.exists() else ""

    def start_master(self) -> None:
        master = self._start("rosmaster", ["rosmaster", "--core", "-p", str(self.master_port)])
        wait_for_port(self.master_port, master)

    def start_bridge(self) -> None:
        script = self.src / "rosbridge_server" / "scripts" / "rosbridge_websocket.py"
        bridge = self._start("rosbridge", [ros_python(), str(script), f"_port:={self.bridge_port}",
                                           "_address:=127.0.0.1"])
        wait_for_port(self.bridge_port, bridge)

    def start_node(self, name: str, *args: str) -> None:
        self._start(name, [ros_python(), str(NODES / f"{name}.py"), *args])

    def kill(self, name: str) -> None:
        """SIGKILL, as a crash: no goodbye on the websocket."""
        process = self._processes.pop(name, None)
        if process is not None and process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)

    def stop(self, name: str) -> None:
        process = self._processes.pop(name, None)
        if process is None or process.poll() is not None:
            return
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=5)

    def close(self) -> None:
        for name in reversed(list(self._processes)):
            self.stop(name)
