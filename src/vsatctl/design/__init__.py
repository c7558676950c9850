"""Robust automatic design: specs in physical units, the beam model and `vsatctl tune`."""
