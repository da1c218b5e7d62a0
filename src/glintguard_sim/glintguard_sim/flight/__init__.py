"""Flying a planner over a scenario: the vehicle model and the closed loop."""
