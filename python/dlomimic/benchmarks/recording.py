"""`dlomimic bench recording`: the segmentation time of a long demonstration and the HDF5
recording's size and write throughput."""
from __future__ import annotations

import os
import time


def recording_figures(seconds: float = 60.0, repeats: int = 10) -> dict:
    """Segmentation time of a 120 s, 1 kHz demonstration with the paper's grasp sequence (target
    < 5 ms), and the demonstration file: size per minute at 1 kHz (no camera), write throughput of
    `append_block` and cost of one-sample `append`."""
    import tempfile

    import numpy as np

    from .._core import segment
    from ..recording.schema import STREAMS
    from ..recording.writer import DemonstrationWriter

    dt = 1e-3
    t = np.arange(120001) * dt
    y = [np.zeros(t.size), np.zeros(t.size)]
    velocity = [np.zeros(t.size), np.zeros(t.size)]
    for arm, close, release in [(0, 10, 30), (1, 20, 45), (1, 55, 72), (0, 65, 88), (1, 80, 105)]:
        y[arm][(t >= close) & (t < release)] = 0.3 + 0.4 * arm
        velocity[arm][(t >= close - 4) & (t < close - 1)] = 0.1  # approach, then 1 s still
    pos = [np.column_stack([np.cumsum(v) * dt, np.zeros(t.size), np.zeros(t.size)]) for v in velocity]
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        segment(t, y[0], y[1], pos[0], pos[1])
        times.append(time.perf_counter() - start)

    n = int(seconds * 1000)
    rng = np.random.default_rng(0)
    block = {"t": np.arange(n) * dt}
    for path, cols in STREAMS:
        if path != "t":
            block[path] = rng.standard_normal((n,) if cols is None else (n, cols))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bench.h5")
        start = time.perf_counter()
        with DemonstrationWriter(path, {}) as writer:
            writer.append_block(block)
        block_s = time.perf_counter() - start
        size = os.path.getsize(path)
        samples = [{p: a[i] for p, a in block.items()} for i in range(3000)]
        start = time.perf_counter()
        with DemonstrationWriter(os.path.join(tmp, "samples.h5"), {}) as writer:
            for sample in samples:
                writer.append(sample)
        sample_s = time.perf_counter() - start
    return {
        "segment_120s_1kHz_ms_min": 1e3 * min(times),
        "segment_120s_1kHz_ms_median": 1e3 * float(np.median(times)),
        "segment_target_under_5ms": bool(min(times) < 5e-3),
        "file_MB_per_minute_1kHz": size / 1e6 * 60.0 / seconds,
        "append_block_MB_per_s": size / 1e6 / block_s,
        "append_block_realtime_factor": seconds / block_s,
        "append_one_sample_us": 1e6 * sample_s / len(samples),
    }
