"""The engine core: the scheduler, the agents, the mirror system and its recognition."""
