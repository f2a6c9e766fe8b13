"""Generated scenarios for batch studies: the paper's cases with fingers moved along their faces and mu varied.

``variants(n, seed)`` gives ``n`` scenario dicts, cycling over the seven paper
scenarios; on the cuboids (examples 1 and 2) every finger slides within its
face (each coordinate not on the face moves by up to 15 % of the half size,
kept within 90 % of it), and on every case the fingers' and the floor's mu are
scaled by a factor in [0.7, 1.3]. All stay valid scenarios (the tests check it).
"""

from __future__ import annotations

import copy
import json
import random
from pathlib import Path
from typing import Any

from benchmarks.cases import PAPER


def _moved(point: list[float], half: list[float], rng: random.Random) -> list[float]:
    out = []
    for c, h in zip(point, half):
        if abs(abs(c) - h) < 1e-9:  # the coordinate that puts the point on its face
            out.append(float(c))
        else:
            out.append(max(-0.9 * h, min(0.9 * h, c + rng.uniform(-0.15, 0.15) * h)))
    return out


def variant(base: dict[str, Any], rng: random.Random, label: str) -> dict[str, Any]:
    """One variant of a paper scenario ``base`` (not modified)."""
    d = copy.deepcopy(base)
    d["name"] = f"{base.get('name', 'scenario')} ({label})"
    box = d["object"]["shape"].get("box")
    if box is not None:
        half = [s / 2 for s in box]
        for f in d["fingers"]:
            f["point"] = _moved(f["point"], half, rng)
    defaults = d.setdefault("finger_defaults", {})
    defaults["mu"] = round(defaults.get("mu", 0.5) * rng.uniform(0.7, 1.3), 6)
    floor = d["environment"]["floor"]
    floor["mu"] = round(floor.get("mu", 0.2) * rng.uniform(0.7, 1.3), 6)
    return d


def variants(n: int, seed: int = 0) -> list[dict[str, Any]]:
    """``n`` generated scenarios, cycling over the paper's seven."""
    bases = [json.loads(p.read_text()) for p in PAPER]
    rng = random.Random(seed)
    return [variant(bases[k % len(bases)], rng, f"variant {k}") for k in range(n)]


def write_variants(folder: Path, n: int, seed: int = 0) -> list[Path]:
    """``variants(n, seed)`` written to ``folder/gen-0000.json`` ...; their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, d in enumerate(variants(n, seed)):
        p = folder / f"gen-{k:04d}.json"
        p.write_text(json.dumps(d))
        paths.append(p)
    return paths
