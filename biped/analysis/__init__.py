"""Numerics of return maps, independent of the robot: :mod:`biped.analysis.floquet`."""
