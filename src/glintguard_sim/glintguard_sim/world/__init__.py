"""The simulated world: scenario families, the ground truth behind them and its measures."""
