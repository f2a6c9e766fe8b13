"""Load one of scipy's compiled extension modules from its file, without importing its package.

``scipy.optimize`` and ``scipy.linalg`` are slow to import (their packages pull in
``scipy._lib``'s array-API layer, which imports ``numpy.f2py`` and ``numpy.testing``)
while a plan needs only a few compiled routines from them.  The extension module is
the same file scipy loads, so its routines give the same numbers; it is loaded under
its bare name and not entered in ``sys.modules``, so ``scipy`` itself is unaffected.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
from pathlib import Path
from types import ModuleType


def load_extension(subpackage: str, name: str) -> ModuleType | None:
    """Return ``scipy/<subpackage>/<name>`` loaded alone; None if scipy has no such extension module."""
    spec = importlib.util.find_spec("scipy")
    if spec is None or spec.origin is None:  # pragma: no cover - scipy is a dependency
        return None
    folder = Path(spec.origin).parent / subpackage
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = folder / f"{name}{suffix}"
        if path.is_file():
            loader = importlib.machinery.ExtensionFileLoader(name, str(path))
            module_spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
            if module_spec is None:  # pragma: no cover
                return None
            try:
                module = importlib.util.module_from_spec(module_spec)
                loader.exec_module(module)
            except ImportError:  # pragma: no cover - a scipy built otherwise
                return None
            return module
    return None  # pragma: no cover - a scipy laid out otherwise


__all__ = ["load_extension"]
