"""Interactive training: an off-policy agent on a reward learned from a teacher's scores."""
