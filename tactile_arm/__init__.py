"""tactile_arm: a simulated whole-body tactile robot arm with a safety loop on touch."""
