#!/usr/bin/env python3
"""CLI work of two ecotwin binaries, side by side in one run (docs/benchmarks.md (b2)).

    python3 benches/cli_ab.py BEFORE_BINARY AFTER_BINARY [REPS]

For each binary, `simulate --vehicle compact-bev --cycle benches/data/udds.csv --json` and
`--version` are run REPS times (default 300), all four interleaved, from the repo root. The CLI
work is the difference of the two medians of the child's CPU time (user + system, getrusage),
as in benches/fastsim_udds.py (measure_cli); the minor page faults are medians too. Run it
from the same machine state for both binaries: that is the point of pairing them.
"""
import os
import resource
import statistics
import subprocess
import sys
from pathlib import Path

ARGS = ["simulate", "--vehicle", "compact-bev", "--cycle", "benches/data/udds.csv", "--json"]


def one(exe: str, args: list[str]) -> tuple[float, int]:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([exe, *args], capture_output=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"{exe} {' '.join(args)} failed: {proc.stderr.decode()[-500:]}")
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return cpu, r1.ru_minflt - r0.ru_minflt


def main() -> None:
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    bins = [str(Path(b).resolve()) for b in sys.argv[1:3]]
    reps = int(sys.argv[3]) if len(sys.argv) == 4 else 300
    os.chdir(Path(__file__).resolve().parent.parent)
    for b in bins:  # warm the page cache
        for _ in range(5):
            one(b, ARGS)
            one(b, ["--version"])
    runs = {b: ([], [], [], []) for b in bins}
    load = os.getloadavg()[0]
    for _ in range(reps):
        for b in bins:
            for k, args in ((0, ARGS), (1, ["--version"])):
                cpu, faults = one(b, args)
                runs[b][k].append(cpu)
                runs[b][k + 2].append(faults)
    med = statistics.median
    for b in bins:
        sim, ver, f_sim, f_ver = runs[b]
        print(
            f"{b}: simulate {med(sim) * 1e6:.0f} µs, --version {med(ver) * 1e6:.0f} µs, "
            f"CLI work {(med(sim) - med(ver)) * 1e6:.0f} µs; minor page faults "
            f"{med(f_sim):.0f} vs {med(f_ver):.0f}"
        )
    print(f"load average {load:.2f} -> {os.getloadavg()[0]:.2f}, {reps} runs each")


if __name__ == "__main__":
    main()
