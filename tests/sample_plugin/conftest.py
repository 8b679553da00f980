"""The project's own test run walks into this folder too, where the sample is not installed:
its tests are then left to tests/testing/test_sample_plugin.py, which installs it and runs them."""

import importlib.util

collect_ignore = [] if importlib.util.find_spec("telesim_circle") else ["tests"]
