"""Layer 0, shared by every layer: input errors, strict YAML, atomic file writes, signals, package data."""
