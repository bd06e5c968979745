"""FAC agent (Foundation-guided Actor-Critic); the agent lands with its own issue."""
