"""Graph launcher, MCAP recorder and player, in-process runner, plots and configs for the VTVL SIL."""
