"""Records synthetic 1 kHz demonstration data at real-time pace until it is killed (the crash test
of tests/python/test_demonstration.py; also a helper module: `synthetic_blocks`).

Usage: python demo_crash_writer.py PATH SEED block|sample
Prints "ready" once the file is open, then "<samples appended> <t of the last sample>" after every
append, so that the parent knows what was recorded when it kills this process.
"""
from __future__ import annotations

import sys
import time

import numpy as np

BLOCK = 10  # samples per append: 10 ms at 1 kHz
RATE_HZ = 1000.0
SCENE = {"tube_length": 1.25, "tube_radius": 0.02, "constraint_gap": 0.05}


def synthetic_blocks(seed: int, stream_columns, block: int = BLOCK):
    """Endless blocks of seeded synthetic data: dicts path -> (block, k) arrays, t = k / 1000."""
    rng = np.random.default_rng(seed)
    k0 = 0
    while True:
        out = {"t": np.arange(k0, k0 + block, dtype=np.float64) / RATE_HZ}
        for path, cols in stream_columns:
            if path != "t":
                out[path] = rng.standard_normal((block,) if cols is None else (block, cols))
        yield out
        k0 += block


def main() -> int:
    from dlomimic.recording import STREAMS, DemonstrationWriter

    path, seed, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    writer = DemonstrationWriter(path, SCENE, rate_hz=RATE_HZ)
    out = sys.stdout
    out.write("ready\n")
    out.flush()
    start = time.monotonic()
    n = 0
    for data in synthetic_blocks(seed, STREAMS):
        t_end = float(data["t"][-1])
        # Real-time pace: never record ahead of the wall clock.
        delay = start + t_end - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        if mode == "block":
            writer.append_block(data)
        else:
            for i in range(BLOCK):
                writer.append({p: a[i] for p, a in data.items()})
        n += BLOCK
        out.write(f"{n} {t_end!r}\n")
        out.flush()
        if t_end > 60.0:  # safety net: the test kills long before
            break
    writer.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
