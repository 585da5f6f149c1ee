#!/usr/bin/python3
"""icocal.read of a 7-day, 100 Hz AX3 file into NumPy: samples per second and peak memory
beside the arrays themselves (docs/python.md, "Speed"). Not a test: a timed script.

    PYTHONPATH=build/python bench/python_read.py [FILE.cwa] [--repeat N] [--threads N]

The default file is bench_cwa's (build/bench/bench_cwa writes it once into $TMPDIR), so the
figure stands beside the C++ reader's BM_CwaDecode on the same bytes; any other recording
works too, e.g. `icocal simulate --out week.cwa --days 7 --rate 100`.
"""

import argparse
import os
import resource
import sys
import threading
import time

import icocal


def peak_rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


def main():
    default = os.path.join(os.environ.get("TMPDIR") or "/tmp", "icocal_bench_60480000.cwa")
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("file", nargs="?", default=default)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--threads", type=int, default=0,
                   help="also read the file in N threads at once (the GIL is released)")
    a = p.parse_args()
    if not os.path.exists(a.file):
        sys.exit(f"{a.file} does not exist: run build/bench/bench_cwa once (it writes it)")
    size_mb = os.path.getsize(a.file) / 1e6
    baseline = peak_rss_mb()
    best_cpu = best_wall = float("inf")
    for _ in range(a.repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        data, info = icocal.read(a.file)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        best_cpu, best_wall = min(best_cpu, cpu), min(best_wall, wall)
        arrays_mb = sum(v.nbytes for v in data.values()) / 2**20
        peak = peak_rss_mb()
        del data
    n = info["samples"]
    print(f"{a.file}: {size_mb:.0f} MB, {n / 1e6:.2f} M samples, {info['rate_hz']:g} Hz")
    print(f"icocal.read: {best_wall:.3f} s wall, {best_cpu:.3f} s CPU (best of {a.repeat}): "
          f"{n / best_cpu / 1e6:.0f} M samples/s on CPU, {n / best_wall / 1e6:.0f} M samples/s "
          f"wall, {size_mb / best_wall:.0f} MB/s")
    print(f"peak RSS {peak:.0f} MiB: baseline (Python, NumPy, icocal) {baseline:.0f} MiB + "
          f"arrays {arrays_mb:.0f} MiB + {peak - baseline - arrays_mb:.1f} MiB besides")
    if a.threads:
        wall = time.perf_counter()
        threads = [threading.Thread(target=icocal.read, args=(a.file,)) for _ in range(a.threads)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        wall = time.perf_counter() - wall
        print(f"{a.threads} threads at once: {wall:.3f} s wall for {a.threads} reads "
              f"({a.threads * n / wall / 1e6:.0f} M samples/s together)")


if __name__ == "__main__":
    main()
