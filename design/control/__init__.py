"""Control laws of the systems, each in the time domain (simulation) and the frequency domain (margins)."""
