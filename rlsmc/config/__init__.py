"""The training config's root declaration (schema.TrainConfig) and its start-up check."""
