"""crushsim: a 2D DEM simulator of crushable granular materials."""

__version__ = "0.1.0"
