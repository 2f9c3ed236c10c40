#!/usr/bin/env python3
"""scripts/bench-table.py on hand-written bench.json files with round numbers, so that every
figure the table derives (frames per second, achieved rates, the roofline bound and the share
of it, the best backend per board) has a known answer worked out here by hand.
Runs with pytest or on its own: python3 scripts/tests/test_bench_table.py"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "bench-table.py")


def case(name, real_us=None, cpu_us=None, unit="us", **counters):
    b = {"name": name, "run_name": name, "run_type": "iteration", "repetitions": 1,
         "repetition_index": 0, "threads": 1, "iterations": 100, "time_unit": unit,
         "real_time": real_us, "cpu_time": cpu_us if cpu_us is not None else real_us}
    b.update(counters)
    return b


def median(name, real, cpu=None, unit="us", **counters):
    b = case(name, real, cpu, unit, **counters)
    b.update(run_type="aggregate", aggregate_name="median", name=name + "_median")
    return b


CONTEXT = {
    "num_cpus": 2, "mhz_per_cpu": 2000, "landsight.board": "test-board", "load_avg": [3.0, 2.5, 2.0],
    "caches": [{"type": "Data", "level": 1, "size": 32768, "num_sharing": 1},
               {"type": "Unified", "level": 2, "size": 262144, "num_sharing": 1}],
    "backend.opencl": "available: Portable Computing Language / pthread-test",
}

# Limits: sse41 u8 1e6 ops in 10 us = 100 G ops/s; avx2 u8 2e6 in 10 us = 200 G; avx2 i16 1e6 in
# 10 us = 100 G; triad 1e5 bytes in 1 us (cache) = 100 GB/s, in 10 us (dram) = 10 GB/s.
SWEEP_BENCHMARKS = [
    # Google Benchmark appends the case's own settings to its name; the table strips them.
    # Repetitions of a limit: the fastest counts (10 us), not the median.
    case("limits/peak/sse41/u8/min_time:0.050/repeats:5", 25, 30, ops=1e6),
    case("limits/peak/sse41/u8/min_time:0.050/repeats:5", 25, 10, ops=1e6),
    case("limits/peak/sse41/u8/min_time:0.050/repeats:5", 25, 40, ops=1e6),
    median("limits/peak/sse41/u8/min_time:0.050/repeats:5", 25, 30, ops=1e6),
    median("limits/peak/avx2/u8/min_time:0.050/repeats:3", 25, 10, ops=2e6),
    median("limits/peak/avx2/i16/min_time:0.050/repeats:3", 25, 10, ops=1e6),
    median("limits/memory/triad/cache/min_time:0.100/repeats:3", 2, 1, bytes=1e5),
    median("limits/memory/triad/dram/min_time:0.100/repeats:3", 20, 10, bytes=1e5),
    # 4e6 ops in 100 us of CPU time = 40 G ops/s; 1e5 bytes fit in L2: bound min(200 G, 100 GB/s x
    # 40 ops/B) = 200 G (u8 peak): 20.0 %.
    median("scaling/fast/avx2/320x240/min_time:0.050/repeats:3", 300, 100, ops=4e6, bytes=1e5),
    # scalar is bounded by the 128-bit baseline (the sse41 row): 4e6 / 400 us = 10 G of 100 G: 10.0 %.
    median("scaling/fast/scalar/320x240/min_time:0.050/repeats:3", 900, 400, ops=4e6, bytes=1e5),
    # 1e6 bytes do not fit in L2: bound min(200 G, 10 GB/s x 4 ops/B = 40 G) = 40 G (dram
    # bandwidth); 4e6 / 200 us = 20 G: 50.0 %.
    median("scaling/fast/avx2/1280x960/min_time:0.050/repeats:3", 500, 200, ops=4e6, bytes=1e6),
    # OpenCL on a CPU device, wall time: 1e6 ops in 1 ms = 1 G; bound: best i16 peak (100 G) x 2
    # CPUs = 200 G: 0.5 %.
    median("scaling/texton/opencl/320x240/25patches/min_time:0.050/repeats:3/real_time", 1000, 10,
           ops=1e6, bytes=1e4),
    # 16 frames in 10 ms = 1600 frames/s; 32 frames in 16 ms = 2000 frames/s (1.25x).
    median("throughput/flow/auto/320x240/1streams/min_time:0.200/repeats:3/real_time", 10, 1, unit="ms",
           frames=16, streams=1),
    median("throughput/flow/auto/320x240/2streams/min_time:0.200/repeats:3/real_time", 16, 1, unit="ms",
           frames=32, streams=2),
]


def run(args, env=None):
    p = subprocess.run([sys.executable, SCRIPT] + args, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        raise AssertionError(f"bench-table.py {args} failed: {p.stderr}")
    return p


def row(text, *starts):
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[: len(starts)] == list(starts):
            return cells
    raise AssertionError(f"no row {starts} in:\n{text}")


def section(text, heading):
    """The text under `heading` up to the next heading."""
    start = text.index(heading) + len(heading)
    ends = [i for i in (text.find("\n## ", start), text.find("\n### ", start)) if i >= 0]
    return text[start: min(ends) if ends else len(text)]


class BenchTableTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, folder, benchmarks, **context):
        os.makedirs(folder, exist_ok=True)
        path = os.path.join(folder, "bench.json")
        with open(path, "w") as f:
            json.dump({"context": dict(CONTEXT, **context), "benchmarks": benchmarks}, f)
        return path

    def test_roofline_shares_and_limits(self):
        path = self.write(os.path.join(self.dir, "b"), SWEEP_BENCHMARKS)
        table = run([path, "--no-plots"]).stdout
        fast = row(table, "fast, 320x240", "avx2")
        self.assertEqual(fast[2:], ["4 M", "100 kB", "40", "40 G", "1 GB/s", "200 G (u8 peak)", "20.0 %"])
        self.assertEqual(row(table, "fast, 320x240", "scalar")[7:], ["100 G (u8 peak)", "10.0 %"])
        self.assertEqual(row(table, "fast, 1280x960", "avx2")[7:], ["40 G (dram bandwidth)", "50.0 %"])
        self.assertEqual(row(table, "texton, 25 patches", "opencl")[7:], ["200 G (i16 peak)", "0.5 %"])
        self.assertEqual(row(table, "sse41")[1], "100 G")  # the peak table's u8 column
        self.assertEqual(row(table, "triad"), ["triad", "100 GB/s", "10 GB/s"])

    def test_share_of_the_default_figures(self):
        # The default case's CPU time (200 us) with its sweep twin's work (4e6 ops, 1e5 bytes):
        # 2e10 ops/s of the 200 G bound, 10.0 %; scalar: 4e6 / 800 us = 5e9 of 100 G, 5.0 %.
        path = self.write(os.path.join(self.dir, "b"), SWEEP_BENCHMARKS + [
            median("fast/avx2/320x240", 250, 200), median("fast/scalar/320x240", 900, 800)])
        shares = section(run([path, "--no-plots"]).stdout, "### The figures above against this machine's limits")
        self.assertEqual(row(shares, "stage"), ["stage", "scalar", "avx2"])
        self.assertEqual(row(shares, "fast, 320x240"), ["fast, 320x240", "5.0 %", "10.0 %"])

    def test_throughput(self):
        path = self.write(os.path.join(self.dir, "b"), SWEEP_BENCHMARKS)
        table = run([path, "--no-plots"]).stdout
        self.assertIn("Load average when the run started: 3.00, 2.50, 2.00 on 2 CPUs: a shared, loaded machine",
                      table)
        self.assertEqual(row(table, "1")[1], "1,600")
        self.assertEqual(row(table, "2 (nproc)")[1], "2,000 (1.25x)")

    def test_plots_or_the_missing_matplotlib_note(self):
        path = self.write(os.path.join(self.dir, "b"), SWEEP_BENCHMARKS)
        # A matplotlib that cannot be imported: the table is still written, and says so.
        fake = os.path.join(self.dir, "fake")
        os.makedirs(os.path.join(fake, "matplotlib"))
        with open(os.path.join(fake, "matplotlib", "__init__.py"), "w") as f:
            f.write("raise ImportError('no matplotlib here')\n")
        p = run([path], env=dict(os.environ, PYTHONPATH=fake))
        self.assertIn("matplotlib is not installed", p.stderr)
        self.assertIn("No plots: matplotlib was not installed", p.stdout)
        self.assertEqual(row(p.stdout, "pixels"), ["pixels", "scalar", "avx2"])  # the sweep table
        self.assertEqual(row(p.stdout, "76,800"), ["76,800", "0.4", "0.1"])  # CPU time: 400 us, 100 us
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            return
        p = run([path])
        self.assertIn("![fast: image size](scaling-fast-size.png)", p.stdout)
        self.assertTrue(os.path.getsize(os.path.join(self.dir, "b", "scaling-fast-size.png")) > 0)

    def test_boards_page(self):
        self.write(os.path.join(self.dir, "board-a"), [
            median("fast/avx2/320x240", 200), median("fast/scalar/320x240", 4000),
            median("lk/sse41/320x240", 500),
        ] + SWEEP_BENCHMARKS, **{"landsight.board": "board-a"})
        self.write(os.path.join(self.dir, "board-b"), [
            case("fast/sse41/320x240", 300), case("fast/scalar/320x240", 5000),
        ], **{"landsight.board": "board-b"})
        readme = os.path.join(self.dir, "README.md")
        with open(readme, "w") as f:
            f.write("# Results\n\nkept\n\n<!-- boards:begin (generated: scripts/bench-table.py --boards) -->\n"
                    "old\n<!-- boards:end -->\n\ntail kept\n")
        run(["--boards", self.dir])
        with open(readme) as f:
            text = f.read()
        self.assertTrue(text.startswith("# Results\n\nkept\n"))
        self.assertTrue(text.endswith("<!-- boards:end -->\n\ntail kept\n"))
        self.assertNotIn("old\n", text)
        self.assertEqual(row(text, "corner detection (FAST), 320x240")[1:], ["14.04", "0.2 (avx2)", "0.3 (sse41)"])
        self.assertEqual(row(text, "tracking (LK, 25 corners), 320x240")[1:], ["4.01", "0.5 (sse41)", "-"])
        self.assertEqual(row(text, "flow frames per second, auto, by parallel streams")[2:],
                         ["1: 1,600, 2: 2,000", "-"])


if __name__ == "__main__":
    unittest.main()
