"""Compiled chain dynamics (placeholder docstring)."""
