"""What is simulated: plants in normal form, references, integrators, uncertainty models."""
