"""The one version string of graspless (pyproject.toml reads it: ``[tool.hatch.version]``)."""

__version__ = "0.1.0"
