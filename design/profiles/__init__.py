"""Motion records the systems are designed and verified on: irregular sea states and their statistics."""
