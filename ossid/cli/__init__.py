"""The ``ossid`` command line (``python -m ossid.cli`` or the ``ossid`` script)."""

from ossid.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
