"""crushsim: a 2D DEM simulator of crushable granular materials.

``crushsim.open_run(path)`` reads a run file (``crushsim.runfile``: the history as a table, the
snapshots, the breakage events, the attributes); it is imported on first use, so that
``import crushsim`` stays light.
"""

__version__ = "0.1.0"

__all__ = ["RunFile", "RunFileDamaged", "RunFileRefused", "__version__", "open_run"]


def __getattr__(name: str):
    if name in ("open_run", "RunFile", "RunFileRefused", "RunFileDamaged"):
        from crushsim import runfile

        return getattr(runfile, name)
    raise AttributeError(f"module 'crushsim' has no attribute {name!r}")
