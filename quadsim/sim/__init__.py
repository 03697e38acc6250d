"""Layer 4: the physics engines behind one adapter interface, the episode runner and its log. Only the engine adapters import an engine."""
