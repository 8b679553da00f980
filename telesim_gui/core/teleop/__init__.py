"""The teleoperation session: pipeline, sources, outputs, E-stop and what the window observes."""
