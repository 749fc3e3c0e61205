"""Analysis of output files: the summary table, the paper's figures and
published transport laws. It reads files only (so it works on old runs) and
never loads the compiled core."""

from bedsim.analysis.summary import analyze, format_table, load_run, load_tilt

__all__ = ["analyze", "format_table", "load_run", "load_tilt"]
