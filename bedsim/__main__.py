"""``python -m bedsim`` is the ``bedsim`` command."""

from bedsim.edge.cli import main

main()
