"""Starting a run: the graph launcher, the SIL run, the open-loop partner, run configuration."""
