"""A running pipeline, assembled in one place: the motion pipeline, its pose source, the robot
output and gripper behind the robot feed, the commands CSV and the session recording, and the
runner's sinks — opened in order, and closed in the reverse order on an ExitStack, whatever was
opened when something failed. The window's session, `run --headless`, the autopilot and the
benchmarks all build their pipeline here (docs/architecture.md).
"""
