"""One error type for bad input, reported as one line naming the key, the value and the rule."""

from __future__ import annotations


class ConfigError(ValueError):
    """Raised for invalid configuration; scripts print it as a single line and exit non-zero."""
