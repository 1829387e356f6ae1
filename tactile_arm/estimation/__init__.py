"""Contact estimation: force vector from joint torques and the contact point (paper 000)."""
