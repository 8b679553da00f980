"""The digital twin: the PyBullet world of the robot and the task, and kinematics on it."""
