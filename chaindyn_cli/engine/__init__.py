"""Derivation: exact trigonometric polynomials, dynamics, compaction. Pure functions of a model."""
