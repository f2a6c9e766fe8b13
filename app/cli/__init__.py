"""The ``graspless`` command line (``app.cli.main:main``)."""

from app.cli.main import main

__all__ = ["main"]
