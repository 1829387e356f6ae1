"""Optical joint torque sensors and their calibration (paper 000, Sec. 2, Fig. 2)."""
