"""One error type for bad input, reported as one line naming the key, the value and the rule."""

from __future__ import annotations

import sys


class ConfigError(ValueError):
    """Raised for invalid configuration; scripts print it as a single line and exit non-zero."""


def usage_error(message: str) -> int:
    """A command-line mistake: one line on stderr, and exit status 2 to return."""
    print(f"rlsmc: error: {message}", file=sys.stderr)
    return 2
