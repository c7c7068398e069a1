"""Batch evaluation: scenario specs, sweeps, executors and resumable result stores."""
