"""Task layer: world relative trajectories, observations, goal grasps (no pydrake)."""
