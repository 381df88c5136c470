"""Below everything: ConfigError, atomic files, logger, provenance, machine info, hparams, cli."""
