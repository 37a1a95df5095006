"""Navigation: right-invariant EKF (paper §6.4), quaternion EKF baseline (§6.3), pad alignment."""
