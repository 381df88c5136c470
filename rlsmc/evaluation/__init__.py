"""Rollouts of any controller, their metrics, robustness maps, policy files, evaluate.py."""
