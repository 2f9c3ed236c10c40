#!/usr/bin/env python3
"""Correctness check of a landsight_bench run (CI, under qemu): every case of the JSON ran
without error (each case compares its output with the scalar backend's, or with OpenCV's for the
scalar case, before timing, and reports a mismatch with SkipWithError, which Google Benchmark
records as "error_occurred" and does not count as a failure of the run), and every stage has at
least one case on each backend named with --require. Prints counts, never times (an emulator's
times mean nothing).
Usage: check-bench-json.py bench.json [--require neon[,scalar...]]"""
import argparse
import json
import sys

STAGES = ["fast", "lk", "fit", "texton", "segment"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json")
    ap.add_argument("--require", default="", help="backends every stage must have a case on")
    args = ap.parse_args()
    with open(args.json) as f:
        data = json.load(f)
    runs = {}  # case name -> error message or None; one entry per case, repetitions folded
    for b in data.get("benchmarks", []):
        if b.get("run_type") == "aggregate":
            continue
        name = b.get("run_name", b["name"])
        if name.endswith("/real_time"):
            name = name[: -len("/real_time")]
        err = b.get("error_message", "error") if b.get("error_occurred") else None
        if runs.get(name) is None:
            runs[name] = err
    failed = {n: e for n, e in runs.items() if e is not None}
    problems = [f"{n}: {e}" for n, e in sorted(failed.items())]
    per_backend = {}
    for n in runs:
        parts = n.split("/")
        if len(parts) >= 2 and parts[0] in STAGES:
            per_backend.setdefault(parts[1], {}).setdefault(parts[0], 0)
            per_backend[parts[1]][parts[0]] += 1
    for backend in filter(None, args.require.split(",")):
        have = per_backend.get(backend, {})
        missing = [s for s in STAGES if not have.get(s)]
        if missing:
            problems.append(f"backend {backend}: no case of {', '.join(missing)}")
    print(f"check-bench-json: {len(runs)} cases, {len(failed)} with an error; per backend: " +
          "; ".join(f"{b} " + " ".join(f"{s}={c}" for s, c in sorted(v.items()))
                    for b, v in sorted(per_backend.items())))
    if not runs:
        problems.append("no benchmark ran")
    for p in problems:
        print(f"check-bench-json: {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
