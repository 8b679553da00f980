"""The study task in the twin: cubes with physics, grasping, and the events detected from them."""
