"""The Python package's benchmark figures (issue targets; not a test: timings vary
with the machine). Run in a venv with the wheel installed:

    python crates/python/bench.py [--sweep-points 10000]

prints: plan_many of 1 000 reference plans on 1 and 2 threads (and the ratio),
the Python overhead per plan (call and conversion of a 1 ms-sampled result, against
the plan's own time), and a sweep of the reference task's script.
"""

import argparse
import time
from pathlib import Path

import cotopp

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "paper1989.rhai"


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--plans", type=int, default=1000)
    ap.add_argument("--sweep-points", type=int, default=10000)
    args = ap.parse_args()
    task = cotopp.reference()
    tasks = [task] * args.plans
    one = best(lambda: cotopp.plan_many(tasks, threads=1))
    two = best(lambda: cotopp.plan_many(tasks, threads=2))
    print(f"plan_many of {args.plans} reference plans: 1 thread {one:.3f} s, 2 threads {two:.3f} s, "
          f"speed-up {one / two:.2f}x")

    # Python's own cost, paired call by call against the planner's own clock (the
    # machine's noise cancels): the call, and the conversion of a 1 ms-sampled
    # result into numpy arrays (sample() against outputs(), which audit alike).
    import statistics

    n = 200
    plan_s, call_s, sample_s, outputs_s = [], [], [], []
    for _ in range(n):
        t0 = time.perf_counter()
        p = cotopp.plan(task)
        t1 = time.perf_counter()
        p.sample()
        t2 = time.perf_counter()
        p.outputs()
        t3 = time.perf_counter()
        plan_s.append(p.timing["total"])
        call_s.append(t1 - t0 - p.timing["total"])
        sample_s.append(t2 - t1)
        outputs_s.append(t3 - t2)
    med = statistics.median
    planned = med(plan_s)
    conversion = med(sample_s) - med(outputs_s)
    print(f"one plan: {planned * 1e3:.3f} ms in the planner (median of {n}); Python's call adds "
          f"{med(call_s) * 1e6:.0f} µs ({med(call_s) / planned * 100:.1f} %), the numpy conversion of a "
          f"1 ms-sampled result {max(conversion, 0) * 1e6:.0f} µs ({max(conversion, 0) / planned * 100:.1f} %); "
          f"sample() in all {med(sample_s) * 1e3:.3f} ms, nearly all of it the audit of the samples "
          f"(what the CLI's --csv pays too)")

    side = max(1, int(round(args.sweep_points ** 0.5)))
    axes = {"mass": [0.5 + 2.5 * k / side for k in range(side)],
            "base_y": [0.9 + 0.1 * k / side for k in range(args.sweep_points // side)]}
    t0 = time.perf_counter()
    rows = cotopp.sweep(SCRIPT, axes=axes)
    dt = time.perf_counter() - t0
    failed = sum(r["error"] is not None for r in rows)
    print(f"sweep of {len(rows)} points of {SCRIPT.name} (mass × base_y): {dt:.1f} s "
          f"({dt / len(rows) * 1e3:.2f} ms a point on all cores; {failed} failed)")


if __name__ == "__main__":
    main()
