"""Experiments, benchmarks and demos."""
