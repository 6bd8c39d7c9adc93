"""Validation cases with analytic solutions, shared by tests/ and bench/."""
