"""Guidance (paper §5): flight phases, ascent guidance, optimal ignition, landing trajectory optimisation."""
