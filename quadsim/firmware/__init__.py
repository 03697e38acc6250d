"""Layer 3: the C firmware seen from Python: header generation, the board file, test vectors, the wire protocol, the cffi binding to the host build and the emulated board image."""
