"""Gain design: the LMIs of Theorems 3.1 and 3.2 with NumPy certificates, and AWC gains for the coupled saturation."""
