"""Reports: plots and benchmarks."""
