"""bedsim: discrete-particle simulation of bedload transport.

Implements the model of Schmeeckle & Nelson (2003, Sedimentology 50, 279-301):
every sphere of a mixed-size bed, resting in its pocket, rolling over one or
two neighbours or saltating, under a turbulent near-bed velocity reduced in
the wakes of upstream grains. See README.md for the commands, docs/engine.md
for the equations and docs/api.md for this Python API.
"""

__version__ = "0.1.0"

from bedsim.api import (  # noqa: E402
    analyze,
    build_bed,
    export,
    load_case,
    render,
    run,
    tilt_test,
    write_bed,
)

__all__ = ["__version__", "analyze", "build_bed", "export", "load_case", "render", "run",
           "tilt_test", "write_bed"]
