"""Shared edges: simulation stepping, recording, pictures, output files, errors."""
