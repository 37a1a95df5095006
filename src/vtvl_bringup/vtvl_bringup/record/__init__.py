"""Recording and replay: the bag library, the recorder and player nodes."""
