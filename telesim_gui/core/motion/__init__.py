"""The pose-to-motion pipeline: from timestamped 6-DoF poses to safe joint commands."""
