"""The per-grain variables a run file stores at every frame (no imports, so
that the case schema can name them without loading netCDF4)."""

FRAME_VARIABLES = ("x", "y", "z", "vx", "vy", "vz", "state", "n_contacts", "xu")
"""The per-grain frame variables, in the order of ``output.variables``."""

REQUIRED_FRAME_VARIABLES = ("x", "y", "z", "state")
"""Those every reader of run files needs (``output.variables`` must keep them)."""
