"""Measured data of the published rigs, each file with its source in its header."""
