"""A sample telesim-gui plug-in: the `circle` pose source (telesim_circle.source)."""
