"""Shared fixtures and tolerances for the whole suite.

Package-specific fixtures live in tests/<package>/conftest.py.
"""
import os

os.environ.setdefault("MUJOCO_GL", "egl")
