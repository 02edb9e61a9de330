"""Command-line interface of the gtp-udrive distribution (``gtp-udrive ...``)."""
