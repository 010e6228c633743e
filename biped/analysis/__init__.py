"""Numerics independent of the robot: return maps (:mod:`biped.analysis.floquet`) and
metastability, the mean first-passage time (:mod:`biped.analysis.metastability`)."""
