"""Benchmarks against named baselines; pipeline is imported first so that MuJoCo gets the renderer's GL backend."""

import pipeline  # noqa: F401
