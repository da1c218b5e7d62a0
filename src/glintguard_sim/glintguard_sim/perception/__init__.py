"""What the UAV's camera sees of the world: masks, rendered frames, their segmentation."""
