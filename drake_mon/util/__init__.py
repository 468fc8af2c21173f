"""Helpers every stage uses and none owns: atomic files, the one error type and its
messages, interrupts, BLAS threads, progress reports."""
