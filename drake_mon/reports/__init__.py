"""Reports: what a command prints and writes about a scenario, made from the analysis, the
metrics and the figures below it (``verify``: :mod:`drake_mon.reports.verify`)."""
