"""The closed loop: coupled plants, THE transition, observations, initial states, physics."""
