"""The one version string of graspless (pyproject.toml reads it: ``[tool.hatch.version]``)."""

__version__ = "0.1.0"
"""The package's version (PEP 440), as ``graspless --version`` prints it."""
