"""Layer 6: batches of episodes: compare, robustness, tune."""
