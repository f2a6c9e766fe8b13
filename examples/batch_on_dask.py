"""A batch study on a local Dask cluster: the pinch at five floor frictions, solved in parallel.

    python examples/batch_on_dask.py [OUT_DIR]

Writes five scenario files into OUT_DIR/inputs, solves them on a local
cluster of two worker processes (``Executor(workers=2)``; ``Executor(
scheduler="tcp://HOST:8786")`` uses a cluster of your own instead) and reads
OUT_DIR/results/summary.jsonl, a line per input (OUT_DIR: the argument, else
$GRASPLESS_EXAMPLES_OUT, else a new temporary folder).

The worker processes import this file again: everything that starts work stays
under ``if __name__ == "__main__":``.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import solver
from solver.studies.batch import collect_inputs, run_batch
from solver.studies.executor import Executor

FRICTIONS = (0.1, 0.2, 0.3, 0.4, 0.5)


def output_folder() -> Path:
    """Where this example writes: the first argument, else $GRASPLESS_EXAMPLES_OUT, else a temporary folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRASPLESS_EXAMPLES_OUT")
    folder = Path(given) if given else Path(tempfile.mkdtemp(prefix="graspless-example-"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def write_inputs(folder: Path) -> list[Path]:
    """Write the pinch with the floor's friction coefficient mu set to each of ``FRICTIONS``, one file each."""
    base = json.loads(solver.preset("ex1-pinch").read_text())
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for mu in FRICTIONS:
        base["name"] = f"pinch, floor mu {mu}"
        base["environment"]["floor"]["mu"] = mu
        path = folder / f"pinch-mu-{mu:.1f}.json"
        path.write_text(json.dumps(base, indent=1) + "\n")
        paths.append(path)
    return paths


def main() -> None:
    """Write the inputs, run the batch on two local workers, read and check the summary."""
    out = output_folder()
    write_inputs(out / "inputs")
    inputs = collect_inputs([out / "inputs"])  # folders and files; each input is classified by its format
    with Executor(workers=2) as ex:  # a distributed.LocalCluster of 2 processes, closed on leaving
        report = run_batch(inputs, out / "results", ex)
    print(f"solved {report.solved}, skipped {report.skipped}, failed {report.failed}; summary {report.summary_path}")

    lines = [json.loads(line) for line in report.summary_path.read_text().splitlines()]
    z_by_mu = {}
    for line in lines:
        mu = float(line["input"].rsplit("-", 1)[1].removesuffix(".json"))
        z_by_mu[mu] = line["best_stability"]
        print(f"  floor mu {mu}: {line['status']}, z = {line['best_stability']}, on {line['worker']}")
    assert report.solved == len(FRICTIONS) and report.failed == 0
    # Sliding friction opposes the motion the fingers must drive: the more of it, the less stable.
    zs = [z_by_mu[mu] for mu in FRICTIONS]
    assert all(z is not None for z in zs) and zs == sorted(zs, reverse=True), zs
    assert abs(z_by_mu[0.2] - 2.372) < 1e-3  # the preset's own friction: the paper's 2.4

    # A rerun skips what is done (the results are newer than their inputs).
    with Executor(workers=0) as ex:  # workers=0: in this process, no cluster
        again = run_batch(collect_inputs([out / "inputs"]), out / "results", ex)
    assert again.skipped == len(FRICTIONS) and again.solved == 0


if __name__ == "__main__":
    main()
