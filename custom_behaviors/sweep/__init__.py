"""Sweeps: seeds x settings on Ray Tune, each trial an ordinary run directory, then a report."""
