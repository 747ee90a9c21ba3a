"""Checks: the independent engine (Pinocchio), published documents, comparisons by meaning."""
