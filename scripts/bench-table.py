#!/usr/bin/env python3
"""Turns a landsight_bench JSON file into a Markdown table shaped like the paper's per-stage
processing-time table (Ho et al., Table "Average processing time for each stage"), with the
paper's on-board ARM numbers beside ours. Uses the median aggregate of each benchmark when the
run had repetitions, otherwise the single run.

With the cases of `landsight_bench --sweeps` in the JSON it adds: the parallel-stream
throughput, this machine's limits, each stage's work per frame and its share of the limit (the
roofline, bench/WORK.md), and the scaling sweeps as tables and PNG plots drawn next to the JSON
(with matplotlib; without it the script says so on stderr and writes the tables only).

Usage: bench-table.py BENCH.json [--no-plots] > table.md
       bench-table.py --boards DIR   rewrites the all-boards comparison in DIR/README.md (between
                                     its "boards:begin" and "boards:end" markers) from every
                                     DIR/<board>/bench.json, and prints it.
Standard library only, matplotlib optional."""
import json
import math
import os
import re
import sys

PAPER_MS = {  # AR.Drone 2 / Bebop, 320x240, 25 corners, 25 samples
    "corner detection": 14.04, "tracking": 4.01, "flow fitting": 2.01,
    "texton distribution": 15.13, "regression": 0.01,
}


counters = {}  # benchmark name -> waits_per_frame (the frame pipeline rows)
records = {}   # benchmark name -> {"real_ms", "cpu_ms", "counters", "label"} (median or single run)
context = {}   # the JSON's context


def base_name(name):
    """The benchmark's name without what Google Benchmark appends to it: /min_time:.. and
    /repeats:.. (cases with their own settings, the sweeps), /real_time (UseRealTime())."""
    name = re.sub(r"/(min_time:[0-9.]+|repeats:[0-9]+|real_time|manual_time)(?=/|$)", "", name)
    return name


def load(path):
    with open(path) as f:
        data = json.load(f)
    times, plain = {}, {}
    counters.clear()
    records.clear()
    context.clear()
    context.update(data.get("context", {}))
    plain_records = {}
    for b in data["benchmarks"]:
        b = dict(b, run_name=base_name(b.get("run_name", b["name"])))
        if b.get("error_occurred"):
            times[b["run_name"]] = None
            continue
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b.get("time_unit", "ns")]
        ms = b["real_time"] * unit
        rec = {"real_ms": ms, "cpu_ms": b.get("cpu_time", b["real_time"]) * unit,
               "counters": {k: v for k, v in b.items() if isinstance(v, (int, float)) and k not in (
                   "real_time", "cpu_time", "iterations", "repetitions", "repetition_index",
                   "threads", "family_index", "per_family_instance_index")},
               "label": b.get("label", "")}
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                times[b["run_name"]] = ms
                records[b["run_name"]] = rec
                if "waits_per_frame" in b:
                    counters[b["run_name"]] = b["waits_per_frame"]
        else:
            plain.setdefault(b["run_name"], []).append(ms)
            plain_records.setdefault(b["run_name"], []).append(rec)
    for name, values in plain.items():
        if name not in times:
            values.sort()
            times[name] = values[len(values) // 2]
        if name not in records:
            recs = sorted(plain_records[name], key=lambda r: r["real_ms"])
            records[name] = recs[len(recs) // 2]
    # A limit is the best the machine can do: the fastest repetition, not the median (on a
    # shared machine a repetition may lose its core to other work).
    for name, recs in plain_records.items():
        if name.startswith("limits/"):
            records[name] = min(recs, key=lambda r: r["cpu_ms"])
    # Aggregates carry no label: take it from the repetitions.
    for name, recs in plain_records.items():
        if name in records and not records[name]["label"]:
            records[name]["label"] = recs[0]["label"]
    return data.get("context", {}), times


def fmt(ms):
    if ms is None:
        return "n/a"
    return f"{ms:.2f}" if ms >= 10 else f"{ms:.3g}"


STAGE_CASES = [  # (row label, benchmark name with {b} for the backend)
    ("fast, 320x240", "fast/{b}/320x240"),
    ("fast, 640x480", "fast/{b}/640x480"),
    ("lk (25 corners), 320x240", "lk/{b}/320x240"),
    ("lk (25 corners), 640x480", "lk/{b}/640x480"),
    ("fit (quadratic, 30 hypotheses)", "fit/{b}/320x240/quadratic"),
    ("texton (25 patches)", "texton/{b}/320x240/25patches"),
    ("texton (1000 patches)", "texton/{b}/320x240/1000patches"),
    ("segment exact, 320x240", "segment/{b}/320x240/exact"),
    ("segment sampled, 320x240", "segment/{b}/320x240/sampled"),
]
ALL_BACKENDS = ["scalar", "sse41", "avx2", "avx512", "neon", "opencl"]  # avx512: segment only


def matrix(t):
    """Every stage on every backend that ran, with the speed-up over scalar."""
    backends = [b for b in ALL_BACKENDS if any(c.format(b=b) in t for _, c in STAGE_CASES)]
    rows = [(label, case) for label, case in STAGE_CASES if any(case.format(b=b) in t for b in backends)]
    if not rows:
        return []
    out = ["## Every stage on every backend (ms; in brackets: scalar / this backend)\n",
           "| stage | " + " | ".join(backends) + " |", "|---|" + "---|" * len(backends)]
    for label, case in rows:
        ref = t.get(case.format(b="scalar"))
        cells = []
        for b in backends:
            name = case.format(b=b)
            if name not in t:
                cells.append("-")
            elif t[name] is None:
                cells.append("error")
            elif b != "scalar" and ref:
                cells.append(f"{fmt(t[name])} ({ref / t[name]:.1f}x)")
            else:
                cells.append(fmt(t[name]))
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    out.append("")
    return out


def pipeline(t):
    """The whole flow half per frame pair (FlowPipeline::process over consecutive real frames)."""
    rows = [(b, t[f"pipeline/{b}/320x240"]) for b in ALL_BACKENDS if f"pipeline/{b}/320x240" in t]
    if not rows:
        return []
    ref = t.get("pipeline/scalar/320x240")
    out = ["## The flow pipeline per frame pair, 320x240 (FAST, selection, LK, fit; consecutive real frames)\n",
           "| backend | ms per frame | scalar / this | device waits per frame |", "|---|---|---|---|"]
    for b, v in rows:
        waits = counters.get(f"pipeline/{b}/320x240")
        ratio = f"{ref / v:.1f}x" if ref and v else "n/a"
        out.append(f"| {b} | {fmt(v)} | {ratio} | {'-' if not waits else f'{waits:g}'} |")
    out.append("")
    out.append("With every flow stage on opencl the pipeline keeps the frame and its pyramid on the device "
               "between frame pairs: one wait for the tracked points and the next frame's corners "
               "together, one for the fit's scores.")
    out.append("")
    return out


# ---- --sweeps: parallel streams, limits, roofline, scaling ----------------------------------

def fps(name):
    """Frames per second of a throughput case: its `frames` counter over its wall time."""
    r = records.get(name)
    if not r or not r["real_ms"] or "frames" not in r["counters"]:
        return None
    return r["counters"]["frames"] / (r["real_ms"] / 1e3)


def throughput():
    rows = {}
    for name in records:
        m = re.match(r"^throughput/(flow|judge)/(\w+)/320x240/(\d+)streams$", name)
        if m:
            rows.setdefault(int(m.group(3)), {})[(m.group(1), m.group(2))] = fps(name)
    if not rows:
        return []
    ncpu = context.get("num_cpus", "?")
    label = records.get("throughput/flow/auto/320x240/1streams", {}).get("label", "")
    judge_label = records.get("throughput/judge/auto/320x240/1streams", {}).get("label", "")
    out = [f"## Parallel streams: frames per second with 1, 2 and nproc ({ncpu}) pipelines side by side\n",
           "Each stream is its own pipeline object in its own thread (README \"Thread safety\"), over the "
           "benchmark sequence at 320x240; frames per second of all streams together, wall clock. "
           f"flow: FlowPipeline::process (FAST, selection, LK, fit), auto = {label or '?'}; judge: a still "
           f"image judged with a 3x3 grid (25 patches per group, one TextonBatch run, ten eps-hats), "
           f"auto = {judge_label or '?'}. In brackets: against 1 stream.\n",
           "| streams | flow, auto | flow, scalar | judge, auto | judge, scalar |", "|---|---|---|---|---|"]
    one = rows.get(1, {})
    for n in sorted(rows):
        cells = []
        for key in (("flow", "auto"), ("flow", "scalar"), ("judge", "auto"), ("judge", "scalar")):
            v = rows[n].get(key)
            if v is None:
                cells.append("-")
            elif n != 1 and one.get(key):
                cells.append(f"{v:,.0f} ({v / one[key]:.2f}x)")
            else:
                cells.append(f"{v:,.0f}")
        name = f"{n}" + (" (nproc)" if str(n) == str(ncpu) else "")
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    out.append("")
    return out


ISAS = ["scalar", "sse41", "avx2", "avx512", "neon"]
CLASSES = ["u8", "i16", "f32", "f64", "u8dot"]
# The element type whose peak each stage is compared with (bench/work.h, OpClass), and where a
# backend computes the stage with other instructions: segment/avx512's dense label grid is the
# brute force by VNNI byte dot products (u8dot, measured on avx512 only).
STAGE_CLASS = {"fast": "u8", "lk": "f32", "fit": "f64", "texton": "i16", "segment": "i16"}
BACKEND_STAGE_CLASS = {("avx512", "segment"): "u8dot"}


def rate(name, counter):
    """counter per second of CPU time (wall time for OpenCL, whose work runs on the device's
    threads): on a shared machine CPU time is what the core spent on this case."""
    r = records.get(name)
    if not r or counter not in r["counters"]:
        return None
    ms = r["real_ms"] if "/opencl/" in name else r["cpu_ms"]
    return r["counters"][counter] / (ms / 1e3) if ms else None


def limits():
    """{"peak": {isa: {class: ops/s}}, "memory": {(kernel, level): bytes/s}}"""
    peak, memory = {}, {}
    for name in records:
        m = re.match(r"^limits/peak/(\w+)/(\w+)$", name)
        if m:
            peak.setdefault(m.group(1), {})[m.group(2)] = rate(name, "ops")
        m = re.match(r"^limits/memory/(\w+)/(\w+)$", name)
        if m:
            memory[(m.group(1), m.group(2))] = rate(name, "bytes")
    return {"peak": peak, "memory": memory}


def l2_bytes():
    for c in context.get("caches", []):
        if c.get("level") == 2 and c.get("type") in ("Unified", "Data"):
            return c["size"]
    return 256 * 1024


def opencl_on_cpu():
    return any(w in context.get("backend.opencl", "").lower() for w in ("pthread", "cpu"))


def isa_of(backend, lim):
    """The instruction set whose peak bounds a backend. The scalar port is compiled for the
    baseline, whose 128-bit vectors -O3 uses (SSE2 on x86-64: the sse41 loops use SSE2
    instructions only; NEON on the ARM presets)."""
    if backend == "scalar":
        for isa in ("sse41", "neon"):
            if isa in lim["peak"]:
                return isa
    return backend


def bound(backend, stage, ops, nbytes, lim):
    """The roofline bound for `ops` operations moving `nbytes` bytes: (ops/s, what limits it),
    or (None, why not). The memory level: cache when the bytes fit L2, else DRAM (triad)."""
    cls = STAGE_CLASS[stage]
    override = BACKEND_STAGE_CLASS.get((backend, stage))
    if override and override in lim["peak"].get(isa_of(backend, lim), {}):
        cls = override
    if backend == "opencl":
        if not opencl_on_cpu():
            return None, "device peak not measured"
        best = max((lim["peak"].get(i, {}).get(cls) or 0 for i in ISAS), default=0)
        peak = best * int(context.get("num_cpus", 1)) if best else None
    else:
        peak = lim["peak"].get(isa_of(backend, lim), {}).get(cls)
    level = "cache" if nbytes <= l2_bytes() else "dram"
    bw = lim["memory"].get(("triad", level))
    if peak is None or bw is None:
        return None, "limit not measured"
    mem = bw * ops / nbytes
    return (peak, f"{cls} peak") if peak <= mem else (mem, f"{level} bandwidth")


ROOFLINE_CASES = [  # (label, sweep case with {b}, stage)
    ("fast, 320x240", "scaling/fast/{b}/320x240", "fast"),
    ("fast, 1280x960", "scaling/fast/{b}/1280x960", "fast"),
    ("lk, 25 corners, 320x240", "scaling/lk/{b}/320x240/25selected", "lk"),
    ("lk, 400 corners, 320x240", "scaling/lk/{b}/320x240/400corners", "lk"),
    ("fit, 25 points, 30 hypotheses", "scaling/fit/{b}/320x240/25points/30hypotheses", "fit"),
    ("fit, 400 points, 30 hypotheses", "scaling/fit/{b}/320x240/400points/30hypotheses", "fit"),
    ("texton, 25 patches", "scaling/texton/{b}/320x240/25patches", "texton"),
    ("texton, every position (74,025)", "scaling/texton/{b}/320x240/74025patches", "texton"),
    ("segment exact, 320x240 (brute-force equivalent)", "scaling/segment/{b}/320x240/exact", "segment"),
]


def si(v, unit=""):
    if v is None:
        return "n/a"
    for div, prefix in ((1e12, "T"), (1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(v) >= div:
            return f"{v / div:.3g} {prefix}{unit}"
    return f"{v:.3g} {unit}".rstrip()


def limits_table(lim):
    if not lim["peak"] and not lim["memory"]:
        return []
    out = ["## This machine's limits (measured in this run: limits/...)\n",
           "Arithmetic peak per instruction set and element type, from a microbenchmark of independent "
           "chains of the instructions the ports use (no FMA: the ports are built without it; i16 = "
           "subtract + 16-bit multiply-add + 32-bit accumulate, 3 ops per value), one core, ops per "
           "second of CPU time. Memory: STREAM copy and triad on doubles, one core, in L2 (`cache`, "
           "192 KiB) and past the last-level cache (`dram`, 96 MiB). Each limit is the fastest of its "
           "repetitions (9 for a peak, 5 for memory).\n"]
    isas = [i for i in ISAS if i in lim["peak"]]
    if isas:
        out += ["| peak (ops/s) | " + " | ".join(CLASSES) + " |", "|---|" + "---|" * len(CLASSES)]
        for i in isas:
            out.append(f"| {i} | " + " | ".join(si(lim["peak"][i].get(c)) for c in CLASSES) + " |")
        out.append("")
    if lim["memory"]:
        out += ["| memory (bytes/s) | cache | dram |", "|---|---|---|"]
        for k in ("copy", "triad"):
            out.append(f"| {k} | {si(lim['memory'].get((k, 'cache')), 'B/s')} | "
                       f"{si(lim['memory'].get((k, 'dram')), 'B/s')} |")
        out.append("")
    return out


def roofline(lim):
    rows = []
    for label, case, stage in ROOFLINE_CASES:
        for b in ALL_BACKENDS:
            name = case.format(b=b)
            r = records.get(name)
            if not r or "ops" not in r["counters"] or "bytes" not in r["counters"]:
                continue
            ops, nbytes = r["counters"]["ops"], r["counters"]["bytes"]
            achieved = rate(name, "ops")
            limit, what = bound(b, stage, ops, nbytes, lim)
            share = f"{achieved / limit * 100:.1f} %" if limit and achieved else "n/a"
            rows.append(f"| {label} | {b} | {si(ops)} | {si(nbytes, 'B')} | {ops / nbytes:.3g} | "
                        f"{si(achieved)} | {si(rate(name, 'bytes'), 'B/s')} | "
                        f"{si(limit) if limit else what} ({what if limit else '-'}) | {share} |")
    if not rows:
        return []
    return ["## Work per frame and share of the limit (roofline)\n",
            "Work counted from the algorithm and its parameters (bench/work.h, derived in bench/WORK.md): "
            "ops = operations on the stage's element type (FAST u8, LK f32, fit f64, textons i16), a lower "
            "bound; bytes = compulsory traffic. Achieved = ops per second of CPU time (OpenCL: wall time) in "
            "the sweep case. Limit = min(peak of the backend's instruction set, bandwidth x ops/bytes), the "
            "bandwidth of L2 when the bytes fit in it, else of DRAM (triad); OpenCL on a CPU device: the best "
            "instruction set's peak x the CPUs; scalar: the baseline's 128-bit peak (SSE2/NEON, which -O3 "
            "vectorises the scalar port with). Exact segmentation counts the brute-force work its "
            "bounds avoid, so its share can pass 100 %; segment/avx512 computes that brute force "
            "(its dense label grid, VNNI byte dot products) and is bounded by the u8dot peak. Elsewhere a share near or above 100 % says that "
            "the port does fewer operations than the count assumes or that the measured peak is low "
            "(it is measured in the same run, on the same possibly shared machine).\n",
            "| case | backend | ops | bytes | ops/byte | achieved ops/s | achieved bytes/s | limit (what) | share |",
            "|---|---|---|---|---|---|---|---|---|"] + rows + [""]


# The default cases whose work a sweep case counts: the same stage, settings and input (the fit's
# twin fits 25 spread corners' flow where the default case fits the selected ones': the same
# count, up to lost points).
TWINS = [  # (row label of matrix(), default case, sweep case, stage)
    ("fast, 320x240", "fast/{b}/320x240", "scaling/fast/{b}/320x240", "fast"),
    ("fast, 640x480", "fast/{b}/640x480", "scaling/fast/{b}/640x480", "fast"),
    ("lk (25 corners), 320x240", "lk/{b}/320x240", "scaling/lk/{b}/320x240/25selected", "lk"),
    ("lk (25 corners), 640x480", "lk/{b}/640x480", "scaling/lk/{b}/640x480/25selected", "lk"),
    ("fit (quadratic, 30 hypotheses)", "fit/{b}/320x240/quadratic", "scaling/fit/{b}/320x240/25points/30hypotheses", "fit"),
    ("texton (25 patches)", "texton/{b}/320x240/25patches", "scaling/texton/{b}/320x240/25patches", "texton"),
    ("segment exact, 320x240 (brute-force equivalent)", "segment/{b}/320x240/exact", "scaling/segment/{b}/320x240/exact", "segment"),
]


def matrix_shares(lim):
    """The share of the roofline bound of each figure of matrix(): the default case's time, the
    work its sweep twin counts."""
    rows, backends = [], [b for b in ALL_BACKENDS if any(records.get(c.format(b=b)) for _, c, _, _ in TWINS)]
    for label, case, twin, stage in TWINS:
        cells, any_share = [], False
        for b in backends:
            r, w = records.get(case.format(b=b)), records.get(twin.format(b=b))
            if not r or not w or "ops" not in w["counters"]:
                cells.append("-")
                continue
            ms = r["real_ms"] if b == "opencl" else r["cpu_ms"]
            ops, nbytes = w["counters"]["ops"], w["counters"]["bytes"]
            limit, what = bound(b, stage, ops, nbytes, lim)
            if not limit or not ms:
                cells.append("n/a")
                continue
            any_share = True
            cells.append(f"{ops / (ms / 1e3) / limit * 100:.1f} %")
        if any_share:
            rows.append(f"| {label} | " + " | ".join(cells) + " |")
    if not rows:
        return []
    return ["### The figures above against this machine's limits\n",
            "Share of the roofline bound (next sections) reached by each figure of the table above: the work "
            "of the stage as its scaling case counts it (the same input), over the case's CPU time (OpenCL: "
            "wall time).\n",
            "| stage | " + " | ".join(backends) + " |", "|---|" + "---|" * len(backends)] + rows + [""]


SWEEPS = [  # (file stem, title, regex over names (group 1 = backend), x from the match, x label)
    ("scaling-fast-size", "fast: image size", r"^scaling/fast/(\w+)/(\d+)x(\d+)$",
     lambda m, r: int(m.group(2)) * int(m.group(3)), "pixels"),
    ("scaling-lk-size", "lk (25 selected corners): image size", r"^scaling/lk/(\w+)/(\d+)x(\d+)/25selected$",
     lambda m, r: int(m.group(2)) * int(m.group(3)), "pixels"),
    ("scaling-lk-corners", "lk at 320x240: corners", r"^scaling/lk/(\w+)/320x240/(\d+)corners$",
     lambda m, r: r["counters"].get("points", int(m.group(2))), "corners"),
    ("scaling-fit-points", "fit (30 hypotheses): flow vectors", r"^scaling/fit/(\w+)/320x240/(\d+)points/30hypotheses$",
     lambda m, r: r["counters"].get("points", int(m.group(2))), "tracked flow vectors"),
    ("scaling-fit-hypotheses", "fit (25 corners): RANSAC hypotheses", r"^scaling/fit/(\w+)/320x240/25points/(\d+)hypotheses$",
     lambda m, r: int(m.group(2)), "hypotheses"),
    ("scaling-texton-patches", "texton at 320x240: patches", r"^scaling/texton/(\w+)/320x240/(\d+)patches$",
     lambda m, r: int(m.group(2)), "patches"),
    ("scaling-segment-size", "segment exact: image size", r"^scaling/segment/(\w+)/(\d+)x(\d+)/exact$",
     lambda m, r: int(m.group(2)) * int(m.group(3)), "pixels"),
]


def sweep_data():
    """{stem: {backend: [(x, ms), ...]}} over the cases that ran."""
    data = {}
    for stem, _, pattern, x_of, _ in SWEEPS:
        for name, r in records.items():
            m = re.match(pattern, name)
            if m and times_ms(name) is not None:
                data.setdefault(stem, {}).setdefault(m.group(1), []).append((x_of(m, r), times_ms(name)))
    for series in data.values():
        for pts in series.values():
            pts.sort()
    return data


def times_ms(name):
    """CPU time for the CPU backends (robust to a loaded machine), wall time for OpenCL."""
    r = records.get(name)
    if not r:
        return None
    return r["real_ms"] if "/opencl/" in name else r["cpu_ms"]


def draw_plots(data, folder):
    """One PNG per sweep in `folder`; returns the file names drawn, or None without matplotlib."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("bench-table.py: matplotlib is not installed: no plots drawn (the tables are written)",
              file=sys.stderr)
        return None
    drawn = []
    for stem, title, _, _, xlabel in SWEEPS:
        if stem not in data:
            continue
        fig, ax = plt.subplots(figsize=(6, 4))
        for b in ALL_BACKENDS:
            if b in data[stem]:
                xs, ys = zip(*data[stem][b])
                ax.plot(xs, ys, marker="o", label=b)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("ms per call (median; CPU time, OpenCL wall)")
        ax.set_title(f"{title} — {context.get('landsight.board', '?')}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(folder, stem + ".png"), dpi=90)
        plt.close(fig)
        drawn.append(stem + ".png")
    return drawn


def scaling(plots_folder):
    data = sweep_data()
    if not data:
        return []
    drawn = draw_plots(data, plots_folder) if plots_folder is not None else None
    out = ["## Scaling: cost against the size of the work (scaling/..., 3 repetitions each)\n",
           "Paper settings otherwise. Medians in ms of CPU time (OpenCL: wall time, its work runs on the "
           "device's threads); x as the case ran it (corners and flow vectors: the counts the frame gave). "
           "Sizes other than the frames' own are the frames resized (bilinear): an upsampled frame is "
           "smoother, with fewer FAST candidates per pixel, so the data-dependent part of a stage grows "
           "more slowly than the pixel count.\n"]
    for stem, title, _, _, xlabel in SWEEPS:
        if stem not in data:
            continue
        series = data[stem]
        backends = [b for b in ALL_BACKENDS if b in series]
        xs = sorted({x for b in backends for x, _ in series[b]})
        out.append(f"### {title}\n")
        if drawn and stem + ".png" in drawn:
            out.append(f"![{title}]({stem}.png)\n")
        out.append(f"| {xlabel} | " + " | ".join(backends) + " |")
        out.append("|---|" + "---|" * len(backends))
        for x in xs:
            vals = {b: dict(series[b]).get(x) for b in backends}
            out.append(f"| {x:,.0f} | " + " | ".join(fmt(vals[b]) if vals[b] is not None else "-" for b in backends) + " |")
        if len(xs) > 1:
            growth = []
            for b in backends:
                (x0, y0), (x1, y1) = series[b][0], series[b][-1]
                if x1 > x0 and y0 > 0:
                    growth.append(f"{b} {math.log(y1 / y0) / math.log(x1 / x0):.2f}")
            out.append("")
            out.append(f"Slope of log(time) against log({xlabel}) from the first to the last point "
                       f"(1 = linear): {', '.join(growth)}.")
        out.append("")
    if drawn is None and plots_folder is not None:
        out.append("(No plots: matplotlib was not installed when this table was generated.)\n")
    return out


# ---- --boards: every board side by side ------------------------------------------------------

BOARD_ROWS = [  # (row, paper's ARM figure in ms or None, regex of the cases whose best is taken)
    ("corner detection (FAST), 320x240", 14.04, r"^fast/(\w+)/320x240$"),
    ("tracking (LK, 25 corners), 320x240", 4.01, r"^lk/(\w+)/320x240$"),
    ("flow fitting (quadratic, 30 hypotheses)", 2.01, r"^fit/(\w+)/320x240/quadratic$"),
    ("flow pipeline per frame pair, 320x240", 20.06, r"^pipeline/(\w+)/320x240$"),
    ("texton distribution (25 patches)", 15.13, r"^texton/(\w+)/320x240/25patches$"),
    ("regression", 0.01, r"^regression/(predict)$"),
    ("segment exact, 320x240", None, r"^segment/(\w+)/320x240/exact$"),
    ("segment sampled, 320x240 (the paper's)", None, r"^segment/(\w+)/320x240/sampled$"),
    ("fast, 640x480", None, r"^fast/(\w+)/640x480$"),
    ("lk (25 corners), 640x480", None, r"^lk/(\w+)/640x480$"),
]


def best_of(t, pattern):
    found = [(v, re.match(pattern, n).group(1)) for n, v in t.items() if re.match(pattern, n) and v is not None]
    return min(found) if found else None


def boards_page(folder):
    boards = []
    for entry in sorted(os.listdir(folder)):
        path = os.path.join(folder, entry, "bench.json")
        if os.path.isfile(path):
            ctx, t = load(path)
            streams = {}
            for name in list(records):
                m = re.match(r"^throughput/flow/auto/320x240/(\d+)streams$", name)
                if m:
                    streams[int(m.group(1))] = fps(name)
            boards.append((entry, ctx, t, streams))
    out = ["Generated by `scripts/bench-table.py --boards results/` from every `results/<board>/bench.json`: "
           "per stage, each board's best backend (the fastest median of its run, in ms; the backend in "
           "brackets). The paper's column: its on-board times (ARM Cortex-A8/A9 of the AR.Drone 2 and Bebop, "
           "Table \"Average processing time for each stage\", 320x240, 25 corners and 25 samples; both "
           "halves together about 35 ms, 28 frames per second); the paper gives no time for its "
           "sliding-window segmentation (it calls it computationally expensive) nor for 640x480. The flow "
           "pipeline's paper figure is its total of the three flow stages, and its frames per second "
           "1000 / 20.06 ms.\n",
           "| stage | paper (ARM) | " + " | ".join(f"`{b[0]}`" for b in boards) + " |",
           "|---|---|" + "---|" * len(boards)]
    for label, paper, pattern in BOARD_ROWS:
        cells = []
        for _, _, t, _ in boards:
            best = best_of(t, pattern)
            cells.append("-" if best is None else f"{fmt(best[0])} ({best[1]})" if best[1] != "predict" else fmt(best[0]))
        out.append(f"| {label} | {fmt(paper) if paper is not None else '-'} | " + " | ".join(cells) + " |")
    if any(b[3] for b in boards):
        cells = []
        for _, ctx, _, streams in boards:
            if not streams:
                cells.append("-")
            else:
                cells.append(", ".join(f"{n}: {v:,.0f}" for n, v in sorted(streams.items()) if v))
        out.append("| flow frames per second, auto, by parallel streams | 50 (1 stream) | " + " | ".join(cells) + " |")
    out.append("")
    out.append("| board | revision | date | CPUs | compiler | frames |")
    out.append("|---|---|---|---|---|---|")
    for entry, ctx, _, _ in boards:
        out.append(f"| `{entry}` | {ctx.get('landsight.revision', '?')} | {ctx.get('date', '?')[:10]} | "
                   f"{ctx.get('num_cpus', '?')} at {ctx.get('mhz_per_cpu', '?')} MHz | "
                   f"{ctx.get('landsight.compiler', '?')} | {ctx.get('landsight.frames', '?')} |")
    out.append("")
    return "\n".join(out)


def update_boards(folder):
    page = boards_page(folder)
    readme = os.path.join(folder, "README.md")
    begin, end = "<!-- boards:begin (generated: scripts/bench-table.py --boards) -->", "<!-- boards:end -->"
    text = open(readme).read() if os.path.isfile(readme) else ""
    if begin in text and end in text:
        text = text[: text.index(begin) + len(begin)] + "\n" + page + "\n" + text[text.index(end):]
    else:
        text = text.rstrip("\n") + "\n\n## Every board side by side\n\n" + begin + "\n" + page + "\n" + end + "\n"
    with open(readme, "w") as f:
        f.write(text)
    print(page)


def main():
    args = sys.argv[1:]
    if args[:1] == ["--boards"] and len(args) == 2:
        update_boards(args[1])
        return
    plots = "--no-plots" not in args
    args = [a for a in args if a != "--no-plots"]
    if len(args) != 1:
        sys.exit("usage: bench-table.py BENCH.json [--no-plots] > table.md | bench-table.py --boards DIR")
    ctx, t = load(args[0])
    backends = sorted({n.split("/")[1] for n in t if n.startswith("fast/")})
    out = []
    out.append(f"# landsight benchmarks — board `{ctx.get('landsight.board', '?')}`\n")
    out.append(f"Revision {ctx.get('landsight.revision', '?')}, {ctx.get('landsight.compiler', '?')}, "
               f"{ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
               f"frames: {ctx.get('landsight.frames', '?')}. Medians of the repetitions, in ms. "
               f"OpenCV {ctx.get('opencv.version', '?')} single-threaded.\n")
    load_avg = ctx.get("load_avg") or []
    if load_avg:
        busy = load_avg[0] > 0.5 * float(ctx.get("num_cpus", 1) or 1)
        out.append(f"Load average when the run started: {', '.join(f'{x:.2f}' for x in load_avg)} on "
                   f"{ctx.get('num_cpus', '?')} CPUs" + (
                       ": a shared, loaded machine. The figures are medians from it; compare ratios "
                       "within this table rather than times across runs.\n" if busy else ".\n"))
    for key in sorted(k for k in ctx if k.startswith("backend.")):
        out.append(f"- {key[8:]}: {ctx[key]}")
    out.append("")
    lim = limits()
    out += matrix(t)
    out += matrix_shares(lim)
    out += pipeline(t)
    out += throughput()
    for size in ("320x240", "640x480"):
        out.append(f"## Optical-flow stages, {size} (paper settings: FAST t=20 + NMS, 25 corners, LK 21x21, 3 levels)\n")
        out.append("| stage | paper (ARM, 320x240) | " + " | ".join(f"fast/{b}" for b in backends) + " |")
        out.append("|---|---|" + "---|" * len(backends))
        # The fit benchmark runs on one flow field (its size does not matter); each column uses
        # its backend's own fit where it has one.
        fit_of = {b: (b, t[f"fit/{b}/320x240/quadratic"]) if f"fit/{b}/320x240/quadratic" in t
                  else ("scalar", t.get("fit/scalar/320x240/quadratic")) for b in backends}
        fit = t.get("fit/scalar/320x240/quadratic")
        fast = {b: t.get(f"fast/{b}/{size}") for b in backends}
        # Each column runs its backend's own lk where it has one, else the scalar reference.
        lk_of = {b: (b, t[f"lk/{b}/{size}"]) if f"lk/{b}/{size}" in t else ("scalar", t.get(f"lk/scalar/{size}"))
                 for b in backends}
        out.append("| corner detection | 14.04 | " + " | ".join(fmt(fast[b]) for b in backends) + " |")
        out.append("| tracking | 4.01 | " + " | ".join(f"{fmt(lk_of[b][1])} ({lk_of[b][0]})" for b in backends) + " |")
        out.append("| flow fitting (quadratic) | 2.01 | " + " | ".join(f"{fmt(fit_of[b][1])} ({fit_of[b][0]})" for b in backends) + " |")
        totals = [None if None in (fast[b], lk_of[b][1], fit_of[b][1]) else fast[b] + lk_of[b][1] + fit_of[b][1]
                  for b in backends]
        out.append("| **total** | **20.06** | " + " | ".join(f"**{fmt(x)}**" for x in totals) + " |")
        out.append("")
        out.append("| peer | landsight | OpenCV | OpenCV / landsight |")
        out.append("|---|---|---|---|")
        best = min(((fast[b], b) for b in backends if fast[b] is not None), default=(None, None))
        cvf = t.get(f"opencv/fast/{size}")
        if best[0] is not None and cvf is not None:
            out.append(f"| FAST (best: {best[1]}) vs cv::FAST | {fmt(best[0])} | {fmt(cvf)} | {cvf / best[0]:.2f}x |")
        lks = {n.split("/")[1]: v for n, v in t.items()
               if n.startswith("lk/") and n.endswith(f"/{size}") and v is not None}
        best_lk = min(((v, b) for b, v in lks.items()), default=(None, None))
        cvl = t.get(f"opencv/lk/{size}")
        for name, value in (("scalar", lks.get("scalar")), (f"best: {best_lk[1]}", best_lk[0])):
            if value is not None and cvl is not None and (name == "scalar" or best_lk[1] != "scalar"):
                out.append(f"| LK ({name}) vs cv::calcOpticalFlowPyrLK | {fmt(value)} | {fmt(cvl)} | {cvl / value:.2f}x |")
        if fit is not None and best_lk[0] is not None and best[0] is not None:
            share = fit / (best[0] + best_lk[0]) * 100
            out.append(f"| fit share of FAST (best) + LK (best) | {fmt(fit)} | | {share:.2f} % |")
        out.append("")
    out.append("## Appearance stages, 320x240 (25 patches of 6x6x3, 30 textons)\n")
    tex_backends = [b for b in ALL_BACKENDS if f"texton/{b}/320x240/25patches" in t]
    out.append("| stage | paper (ARM, 320x240) | " + " | ".join(f"texton/{b}" for b in tex_backends) + " |")
    out.append("|---|---|" + "---|" * len(tex_backends))
    tex = {b: t.get(f"texton/{b}/320x240/25patches") for b in tex_backends}
    reg = t.get("regression/predict")
    out.append("| texton distribution | 15.13 | " + " | ".join(fmt(tex[b]) for b in tex_backends) + " |")
    out.append("| regression | 0.01 | " + " | ".join(fmt(reg) for _ in tex_backends) + " |")
    totals = [None if None in (tex[b], reg) else tex[b] + reg for b in tex_backends]
    out.append("| **total** | **15.14** | " + " | ".join(f"**{fmt(x)}**" for x in totals) + " |")
    out.append("")
    seg_backends = sorted({n.split("/")[1] for n in t if n.startswith("segment/")})
    out.append("## Segmentation, 320x240 (window 50, stride 4; sampled: 50 patches per window)\n")
    out.append("| mode | " + " | ".join(f"segment/{b}" for b in seg_backends) + " |")
    out.append("|---|" + "---|" * len(seg_backends))
    ex = {b: t.get(f"segment/{b}/320x240/exact") for b in seg_backends}
    sa = {b: t.get(f"segment/{b}/320x240/sampled") for b in seg_backends}
    out.append("| exact (every patch position, integral image) | " + " | ".join(fmt(ex[b]) for b in seg_backends) + " |")
    out.append("| sampled (the paper's) | " + " | ".join(fmt(sa[b]) for b in seg_backends) + " |")
    out.append("| sampled / exact | " + " | ".join(
        f"{sa[b] / ex[b]:.2f}x" if ex[b] and sa[b] else "n/a" for b in seg_backends) + " |")
    scalar_sampled = sa.get("scalar")
    if scalar_sampled:
        out.append("| scalar sampled / exact | " + " | ".join(
            f"{scalar_sampled / ex[b]:.2f}x" if ex[b] else "n/a" for b in seg_backends) + " |")
    out.append("")
    faiss = t.get("faiss/segment/320x240/exact")
    best_ex = min(((v, b) for b, v in ex.items() if v is not None and b != "opencl"), default=(None, None))
    if faiss is not None and best_ex[0] is not None:
        out.append("| peer (every position labelled) | landsight | faiss IndexFlatL2, 1 thread | faiss / landsight |")
        out.append("|---|---|---|---|")
        out.append(f"| exact, 30 textons (best CPU: {best_ex[1]}) | {fmt(best_ex[0])} | {fmt(faiss)} | {faiss / best_ex[0]:.1f}x |")
        ex50 = {b: t.get(f"segment/{b}/320x240/exact/50-textons") for b in seg_backends}
        best50 = min(((v, b) for b, v in ex50.items() if v is not None and b != "opencl"), default=(None, None))
        faiss50 = t.get("faiss/segment/320x240/exact/50-textons")
        if faiss50 is not None and best50[0] is not None:
            out.append(f"| exact, 50 textons (the landsight preset's; best CPU: {best50[1]}) | {fmt(best50[0])} | {fmt(faiss50)} | {faiss50 / best50[0]:.1f}x |")
        out.append(f"\nfaiss BLAS: {ctx.get('faiss.blas', '?')}.\n")
    others = [n for n in sorted(t) if n.startswith(("regression/", "ssl/", "texton/"))]
    if others:
        out.append("## Other cases\n")
        out.append("| benchmark | median (ms) |")
        out.append("|---|---|")
        for n in others:
            out.append(f"| `{n}` | {fmt(t[n])} |")
        out.append("")
    out += roofline(lim)
    out += limits_table(lim)
    out += scaling(os.path.dirname(os.path.abspath(args[0])) if plots else None)
    print("\n".join(out))


if __name__ == "__main__":
    main()
