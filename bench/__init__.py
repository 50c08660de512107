"""Benchmarks (``make bench``): timings of our solvers and of the peers a user would pick instead."""
