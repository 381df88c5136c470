"""The DDPG agent: networks, component builders, the one factory, update and target update."""
