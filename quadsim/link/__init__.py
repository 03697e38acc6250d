"""Layer 6: the serial link on the host side: the client and the server that serves a simulated robot."""
