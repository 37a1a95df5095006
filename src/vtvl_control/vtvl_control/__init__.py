"""VTVL control (paper §7): design models, LQR / PID / MPC / NMPC controllers and their nodes."""
