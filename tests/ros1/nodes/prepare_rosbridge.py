"""Makes a rosbridge_suite (ROS 1) source folder runnable beside Debian's ROS 1, into OUT_DIR:

- rosbridge_msgs (rosbridge_server's ConnectedClients) and rosauth's Authentication service,
  generated with genpy: rosbridge_server imports both, and Debian packages neither (rosauth's
  service is only used with authentication on; its ROS 1 definition is written here);
- a catkin package.xml for each message package rosbridge is asked to load: rosbridge calls
  roslib's load_manifest() before importing a message module, and Debian's python3-*-msgs ship
  the modules without the manifests.

Run with the system's python3: prepare_rosbridge.py ROSBRIDGE_SRC OUT_DIR
"""

import sys
from pathlib import Path

import genpy.generate_initpy
import genpy.generator

MESSAGE_PACKAGES = ("std_msgs", "geometry_msgs", "sensor_msgs", "rosgraph_msgs")
AUTHENTICATION_SRV = """string mac
string client
string dest
string rand
time t
string level
time end
---
bool authenticated
"""
MANIFEST = """<?xml version="1.0"?>
<package format="2">
  <name>{name}</name>
  <version>0.0.0</version>
  <description>Manifest for Debian's {name} Python messages, for rosbridge's loader</description>
  <maintainer email="nobody@example.org">nobody</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
"""


def generate(generator, package: str, files, out: Path, search: dict) -> None:
    target = out / "python" / package / ("srv" if isinstance(generator, genpy.generator.SrvGenerator) else "msg")
    code = generator.generate_messages(package, [str(f) for f in files], str(target), search)
    if code:
        raise SystemExit(f"genpy could not generate {package}")
    genpy.generate_initpy.write_modules(str(target))
    (target.parent / "__init__.py").touch()


def main() -> None:
    src, out = Path(sys.argv[1]), Path(sys.argv[2])
    std_msgs = "/usr/share/std_msgs/msg"
    msgs = src / "rosbridge_msgs" / "msg"
    generate(genpy.generator.MsgGenerator(), "rosbridge_msgs", sorted(msgs.glob("*.msg")), out,
             {"rosbridge_msgs": [str(msgs)], "std_msgs": [std_msgs]})
    srv_dir = out / "rosauth_srv"
    srv_dir.mkdir(parents=True, exist_ok=True)
    (srv_dir / "Authentication.srv").write_text(AUTHENTICATION_SRV)
    generate(genpy.generator.SrvGenerator(), "rosauth", [srv_dir / "Authentication.srv"], out,
             {"std_msgs": [std_msgs]})
    for name in MESSAGE_PACKAGES:
        folder = out / "packages" / name
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "package.xml").write_text(MANIFEST.format(name=name))


if __name__ == "__main__":
    main()
