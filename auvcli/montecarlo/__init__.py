"""Monte Carlo robustness analysis of the sliding-mode yaw law."""
