"""Devices: pose sources, grippers and robot outputs (base classes and simulated twins)."""
