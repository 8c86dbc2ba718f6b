"""The Wind's turbulence series (hgrbs.turbine.wind): the time pyconturb takes to make one 660 s series at the hub
point and as the rotor-effective wind (24 points), with pyconturb's default of one frequency a chunk against the
Wind's NF_CHUNK, measured side by side in one run (each best of --rounds).

    PYTHONPATH=fmu_src .venv/bin/python benchmarks/bench_wind.py [--rounds 2]

Prints measured numbers only (no assertion: speed targets live here, not in the tests).
"""
from __future__ import annotations

import argparse
import time

from hgrbs.turbine import wind as W


def _series_time(chunk: int, disc, rounds: int) -> float:
    best = float("inf")
    saved = W.NF_CHUNK
    W.NF_CHUNK = chunk                    # the benchmark's one knob: the module constant the series reads
    try:
        for k in range(rounds):
            W._pyconturb_series.cache_clear()
            t0 = time.perf_counter()
            W._pyconturb_series(11.0, 2.216, 84.0, 660.0, 0.05, 1 + k, disc)
            best = min(best, time.perf_counter() - t0)
    finally:
        W.NF_CHUNK = saved
        W._pyconturb_series.cache_clear()
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args(argv)
    _series_time(W.NF_CHUNK, None, 1)     # pyconturb's import, once, outside the timings
    print(f"one 660 s series at 0.05 s (13 200 samples), best of {a.rounds}:")
    print(f"{'where':28s} {'1 frequency a chunk [s]':>24s} {f'NF_CHUNK = {W.NF_CHUNK} [s]':>20s} {'ratio':>7s}")
    for name, disc in (("hub point", None), ("rotor-effective (24 points)", (35.0, 0.2))):
        one = _series_time(1, disc, a.rounds)
        ours = _series_time(W.NF_CHUNK, disc, a.rounds)
        print(f"{name:28s} {one:24.2f} {ours:20.2f} {one / ours:7.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
