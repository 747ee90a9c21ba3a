"""Generated code (C, Python, Octave) from a derivation. Returns strings; only the writer touches the disk."""
