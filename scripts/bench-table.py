#!/usr/bin/env python3
"""Turns a landsight_bench JSON file into a Markdown table shaped like the paper's per-stage
processing-time table (Ho et al., Table "Average processing time for each stage"), with the
paper's on-board ARM numbers beside ours. Uses the median aggregate of each benchmark when the
run had repetitions, otherwise the single run. Standard library only."""
import json
import sys

PAPER_MS = {  # AR.Drone 2 / Bebop, 320x240, 25 corners, 25 samples
    "corner detection": 14.04, "tracking": 4.01, "flow fitting": 2.01,
    "texton distribution": 15.13, "regression": 0.01,
}


counters = {}  # benchmark name -> waits_per_frame (the frame pipeline rows)


def load(path):
    with open(path) as f:
        data = json.load(f)
    times, plain = {}, {}
    counters.clear()
    # UseRealTime() (the OpenCL cases) appends "/real_time" to a benchmark's name.
    def base(name):
        return name[: -len("/real_time")] if name.endswith("/real_time") else name
    for b in data["benchmarks"]:
        b = dict(b, run_name=base(b.get("run_name", b["name"])))
        if b.get("error_occurred"):
            times[b["run_name"]] = None
            continue
        unit = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[b.get("time_unit", "ns")]
        ms = b["real_time"] * unit
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                times[b["run_name"]] = ms
                if "waits_per_frame" in b:
                    counters[b["run_name"]] = b["waits_per_frame"]
        else:
            plain.setdefault(b["run_name"], []).append(ms)
    for name, values in plain.items():
        if name not in times:
            values.sort()
            times[name] = values[len(values) // 2]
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
ALL_BACKENDS = ["scalar", "sse41", "avx2", "neon", "opencl"]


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


def main():
    ctx, t = load(sys.argv[1])
    backends = sorted({n.split("/")[1] for n in t if n.startswith("fast/")})
    out = []
    out.append(f"# landsight benchmarks — board `{ctx.get('landsight.board', '?')}`\n")
    out.append(f"Revision {ctx.get('landsight.revision', '?')}, {ctx.get('landsight.compiler', '?')}, "
               f"{ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
               f"frames: {ctx.get('landsight.frames', '?')}. Medians of the repetitions, in ms. "
               f"OpenCV {ctx.get('opencv.version', '?')} single-threaded.\n")
    for key in sorted(k for k in ctx if k.startswith("backend.")):
        out.append(f"- {key[8:]}: {ctx[key]}")
    out.append("")
    out += matrix(t)
    out += pipeline(t)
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
        out.append(f"| exact (best CPU: {best_ex[1]}) | {fmt(best_ex[0])} | {fmt(faiss)} | {faiss / best_ex[0]:.1f}x |")
        out.append(f"\nfaiss BLAS: {ctx.get('faiss.blas', '?')}.\n")
    others = [n for n in sorted(t) if n.startswith(("regression/", "ssl/", "texton/"))]
    if others:
        out.append("## Other cases\n")
        out.append("| benchmark | median (ms) |")
        out.append("|---|---|")
        for n in others:
            out.append(f"| `{n}` | {fmt(t[n])} |")
        out.append("")
    print("\n".join(out))


if __name__ == "__main__":
    main()
