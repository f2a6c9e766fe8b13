"""Task functions for the executor tests, in a light module: Dask workers import it without the test stack."""

from __future__ import annotations

import time
from pathlib import Path


def square(x: int) -> int:
    """x^2; an odd x raises (an error of that item alone)."""
    if x % 2:
        raise ValueError(f"odd item {x}")
    return x * x


def marked_square(item: tuple[int, str]) -> int:
    """x^2 after half a second; first marks ``DIR/x.WORKERNAME.start`` so a test sees where it began."""
    from distributed import get_worker

    x, folder = item
    (Path(folder) / f"{x}.{get_worker().name}.start").touch()
    time.sleep(0.5)
    return x * x
