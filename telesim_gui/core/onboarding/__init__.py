"""Plug-and-play onboarding: a working profile for any fixed-base arm from its URDF alone."""
