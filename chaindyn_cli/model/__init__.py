"""Description of a linkage: spec files, symbols (and, later, URDF). Imports nothing of the later stages."""
