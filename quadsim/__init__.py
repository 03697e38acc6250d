"""quadsim: physics testbed for the 2018 thesis quadruped (four legs, twelve SG-90 servos)."""

__version__ = "0.1.0"
