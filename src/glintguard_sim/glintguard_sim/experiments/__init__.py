"""Campaigns, sweeps, ablations, their plots and the generated results."""
