"""The command-line layer: one module per ``drake-mon`` subcommand that does more than call
one library function (read the inputs, call the library, write the files, print one line).

:mod:`drake_mon.cli` parses the arguments, checks the output paths and dispatches here; the
library modules (``analysis``, ``animate``, ``campaign``, …) neither parse nor print.
"""
