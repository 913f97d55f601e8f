"""Time importing (retargeting) every take of the data folder onto the canonical skeleton.

Usage: python benchmarks/bench_import.py [DATA_ROOT]
Prints takes, frames, wall time, frames per second and per-source times.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from gesticulate.importers.catalog import find_takes
from gesticulate.paths import default_data_root


def main(data_root: Path) -> None:
    takes = find_takes(data_root)
    if not takes:
        raise SystemExit(f"no takes under {data_root}")
    per_source: dict[str, list[float]] = {}
    frames = 0
    start = time.perf_counter()
    for take in takes:
        t0 = time.perf_counter()
        motion = take.load()
        per_source.setdefault(take.source, []).append(time.perf_counter() - t0)
        frames += motion.num_frames
    total = time.perf_counter() - start
    print(f"imported {len(takes)} takes, {frames} frames at 30 fps ({frames / 30 / 60:.1f} min of motion)")
    print(f"wall time {total:.1f} s, {frames / total:.0f} frames/s, one process")
    for source, times in sorted(per_source.items()):
        print(f"  {source:7} {len(times):4d} takes  {sum(times):6.1f} s  (mean {1000 * sum(times) / len(times):.0f} ms)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else default_data_root())
