"""Benchmark runner and its reports: problems x solvers x sizes, rendered as tables and figures."""
