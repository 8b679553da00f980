"""What the suite's own session tests share: a stand-in robot controller and a ROS arm (each said
to be one), a log of what a session sends, and an experimenter's moves. The device stand-ins a
plug-in author needs too (firmware, a rosbridge server, vendor libraries) are in
telesim_gui.testing."""
