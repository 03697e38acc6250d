"""Layer 7: the `quadsim` command line; each `*_cmd` module registers one command. Thin: parse, call, print."""
