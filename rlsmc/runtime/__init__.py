"""Below everything: ConfigError, config key declarations and their check (keys, validate),
the command-line preflight, atomic files, logger, provenance, machine info, hparams, cli."""
