"""Benchmark and paper-reproduction CLI for the reference controllers (python -m baselines)."""
