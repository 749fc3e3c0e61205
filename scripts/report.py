"""Shared by the benchmark scripts: write a Markdown report and echo it, and
the engines for contacts among moving grains they compare."""

from __future__ import annotations

from pathlib import Path

# the engines for contacts among moving grains: their `--set` keys
# (collisions.moving and its options)
ENGINES = {
    "binary": ["collisions.moving=binary"],
    "cluster-step-end": ["collisions.moving=cluster", "collisions.cluster_events=step_end"],
}


def write_report(path, lines):
    """Write ``lines`` (one per row, no newlines) to ``path`` and print them."""
    text = "\n".join(lines) + "\n"
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text)
    print(text)
