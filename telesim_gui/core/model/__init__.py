"""Robot models: reading URDF files and assembling the file the twin loads."""
