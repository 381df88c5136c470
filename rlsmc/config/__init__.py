"""The configuration schema every key is checked against at start-up (names, types)."""
