"""TacLink: the soft, barrel-shaped, vision-based tactile link (paper 001)."""
