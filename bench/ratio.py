"""Two tools timed in alternation on one input, and the ratio of their medians.

    python -m bench.ratio triangle breakline-chew adversarial_16000 --rounds 8 --per-round 3

Each round runs the slow tool once and the fast one ``--per-round`` times,
every run in a fresh process (``bench.run_one``), so that both see the same
stretches of this VM's stalls; BENCHMARKS.md's blocks of runs do not (a
tool's runs there are minutes apart from the other's). Prints the medians
and ranges of both and the ratio of the medians.
"""

from __future__ import annotations

import argparse
import statistics
import sys

from bench.run_all import run_process


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("slow")
    ap.add_argument("fast")
    ap.add_argument("input")
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--per-round", type=int, default=3)
    ap.add_argument("--python", default=sys.executable)
    args = ap.parse_args(argv)
    times: dict[str, list[float]] = {args.slow: [], args.fast: []}
    for _ in range(args.rounds):
        for tool, count in ((args.slow, 1), (args.fast, args.per_round)):
            for _ in range(count):
                res = run_process(args.python, tool, args.input, timeout=900)
                if "error" in res:
                    print(f"{tool}: {res['error']}", file=sys.stderr)
                    return 1
                times[tool].append(res["seconds"])
    for tool, ts in times.items():
        print(f"{tool:16s} median {statistics.median(ts):.4f} s  range {min(ts):.4f}-{max(ts):.4f}  runs {len(ts)}")
    ratio = statistics.median(times[args.slow]) / statistics.median(times[args.fast])
    print(f"ratio of medians: {ratio:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
