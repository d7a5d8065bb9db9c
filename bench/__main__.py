"""Run the benchmarks: python -m bench [NAME ...]  (NAME: io, index, normals, ... ; default all).

Each bench/bench_NAME.py defines run(report). In-process rows run with numpy's defaults, as a
library user has them; rows that run the `meshtool` command get what the command line sets up
(it turns numpy's huge-page advice off: see meshtool.cli._no_huge_pages). Inputs are generated
deterministically under bench/out/ (cached between runs). Figures print as one table per benchmark.
"""

import importlib
import pkgutil
import sys
import time
from pathlib import Path

from . import common


def main(argv):
    modules = pkgutil.iter_modules([str(Path(__file__).parent)])
    names = sorted(m.name[len("bench_"):] for m in modules if m.name.startswith("bench_"))
    wanted = argv or names
    unknown = [n for n in wanted if n not in names]
    if unknown:
        sys.exit(f"unknown benchmark(s): {', '.join(unknown)}; have: {', '.join(names)}")
    common.print_machine()
    t0 = time.perf_counter()
    for name in wanted:
        module = importlib.import_module(f"bench.bench_{name}")
        report = common.Report(name)
        module.run(report)
        report.close()
    print(f"\nall benchmarks: {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
