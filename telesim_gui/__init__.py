"""TELESIM-GUI: teleoperate any robot arm through a digital twin and run user studies with it."""

__version__ = "0.1.0"
