"""Robot profiles: the schema, loading with messages a person can act on, and the registry."""

from telesim_gui.core.config.problems import Problem, ProfileInvalid
from telesim_gui.core.config.profile import RobotProfile

__all__ = ["Problem", "ProfileInvalid", "RobotProfile"]
