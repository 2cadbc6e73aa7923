"""ncskit.simulation: the networked loop, baselines, Monte Carlo and UUB validation."""
