"""Benchmark runner, reports and the `pathlife` command line."""
