"""Many trials: Monte Carlo sweeps, `krlgen tune`, every fault run and judged."""
