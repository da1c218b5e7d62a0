"""River scenarios, closed-loop simulation, experiments, plots and the ``glintguard`` CLI."""
