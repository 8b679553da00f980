"""The pipeline benchmark: scripted runs, an independent audit of what was released, a baseline."""
