"""What a driver plug-in's author tests with (docs/plugins.md), and what the project's own tests use.

- `conformance`: the contract every pose source, robot output and gripper keeps, as pytest test
  classes to subclass (PoseSourceConformance, RobotOutputConformance, GripperConformance).
- `clock.FakeClock`: a monotonic clock the test turns by hand.
- Stand-ins for what cannot run on a developer's machine, each said to be one: the T42 gripper's
  Arduino on a pseudo-terminal (`arduino_t42`), a rosbridge server on loopback
  (`rosbridge_server`), and the Python interfaces of ur_rtde (`fake_ur_rtde`,
  `fake_ur_rtde_stream`), pyopenvr (`fake_openvr`) and pyspacemouse (`fake_pyspacemouse`).

Nothing here imports Qt, and the core never imports this package (pyproject.toml's
import-linter contracts). The rosbridge stand-in needs `websockets`, which the `test` extra has.
"""
