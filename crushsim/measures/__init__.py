"""Measures of a disk assembly that runs and analysis share: disk areas in regions, void ratio
and coordination (geometry), gradings, fractal dimension and breakage indices (grading). Pure
numpy: they read arrays and know nothing of runs or files."""
