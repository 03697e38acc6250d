"""Layer 2, pure: the gait controller (WalkScript and its turn planners) and the registered variants."""
