"""Times this checkout's execution against the build of another git revision
(`dlomimic bench execution --compare REV`): `build_revision` checks the revision out in a detached
git worktree under build/compare/<commit> and builds its _core module with CMake (Release, the
module target only, cached); `timed_execution` runs one execution in a fresh interpreter that
imports dlomimic from a given python/ folder; `compare_figures` interleaves the two builds.

It shells out to git and cmake and works only from a git checkout with the C++ toolchain, which
makes it a developer's tool; it is a library module all the same because `--compare` is an option
of the installed `dlomimic bench execution`, and tools/ is neither installed nor importable from
the package. `execution_figures` is its one user; at module level it imports nothing of the
library.
"""
from __future__ import annotations

import json
import logging
import os
from pathlib import Path

log = logging.getLogger(__name__)

# The measurement a revision under comparison runs in a subprocess: public API only (every build
# since the first execution has it), so the same script times the current and an older build.
_TIMED_EXECUTION = """
import json, sys, time
import dlomimic
try:
    from dlomimic import simulation as sim
except ImportError:  # a build from before the simulation package: the module dlomimic.sim
    from dlomimic import sim
demo, condition, seed, perception = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
record = sys.argv[5] if len(sys.argv) > 5 and sys.argv[5] else None  # a path: the execution is recorded
demo = dlomimic.Demonstration.load(demo)
# The scene as recorded, less the fields this build does not know (added since): their defaults.
known = sim.SceneParams().to_dict()
scene = sim.SceneParams.from_dict({k: v for k, v in demo.scene.items() if k in known})
cpu0, wall0 = time.process_time(), time.perf_counter()
if hasattr(dlomimic, "RunOptions"):  # a revision with the typed options
    run = dlomimic.RunOptions(perception=perception, record=record, overwrite=True)
    result = dlomimic.execute(demo, condition, seed, run=run, scene=scene)
else:
    result = dlomimic.execute(demo, condition, seed, perception=perception, scene=scene)
print(json.dumps({"robot_time_s": result.time_s, "wall_time_s": time.perf_counter() - wall0,
                  "cpu_s": time.process_time() - cpu0,
                  "reason": getattr(result.reason, "name", result.reason),  # a RunReason, or text in older builds
                  "constraint_1": result.constraint_1, "constraint_2": result.constraint_2,
                  "peak_force": result.peak_force,
                  # older builds have no timing breakdown
                  "recording_s": getattr(result, "timing", {}).get("recording_s")}))
"""


def build_revision(rev: str) -> Path:
    """The python/ folder of `rev`'s checkout with its _core module built (cached under
    build/compare/<commit>): a detached git worktree, CMake in Release, the module target only."""
    import subprocess
    import sys

    top = Path(subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                              check=True).stdout.strip())
    sha = subprocess.run(["git", "-C", str(top), "rev-parse", "--verify", f"{rev}^{{commit}}"],
                         capture_output=True, text=True, check=True).stdout.strip()
    root = top / "build" / "compare" / sha[:12]
    module_dir = root / "python" / "dlomimic"
    if not any(module_dir.glob("_core*.so")):
        if not root.exists():
            subprocess.run(["git", "-C", str(top), "worktree", "add", "--detach", str(root), sha], check=True,
                           capture_output=True)
        log.info("building %s (%s) in %s ...", rev, sha[:12], root)
        build = root / "build"
        subprocess.run(["cmake", "-S", str(root), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                        "-DDLOMIMIC_BUILD_TESTS=OFF", "-DDLOMIMIC_BUILD_BENCHMARKS=OFF",
                        f"-DDLOMIMIC_MODULE_DIR={module_dir}", f"-DPython_EXECUTABLE={sys.executable}"],
                       check=True, capture_output=True)
        subprocess.run(["cmake", "--build", str(build), "-j", str(os.cpu_count() or 1), "--target", "_core"],
                       check=True, capture_output=True)
    return root / "python"


def timed_execution(python_dir, demo: str, condition: str, seed: int, perception: str,
                    record: bool = False) -> dict:
    """Times one execution in a fresh interpreter that imports dlomimic from `python_dir` (recorded
    to a temporary file if `record`)."""
    import subprocess
    import sys
    import tempfile

    env = dict(os.environ, PYTHONPATH=str(python_dir))
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "execution.h5") if record else ""
        run = subprocess.run([sys.executable, "-c", _TIMED_EXECUTION, demo, condition, str(seed), perception, path],
                             capture_output=True, text=True, env=env)
    if run.returncode != 0:
        from .. import Error
        raise Error(f"the timed execution with dlomimic from {python_dir} failed:\n{run.stderr.strip()}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def compare_figures(rev: str, demo: str, condition: str, seed: int, perception: str, repeats: int,
                    record: bool = False) -> dict:
    """This checkout against `rev`, interleaved (this, rev, this, rev, ...) in one run so the load
    of the machine hits both alike: best and median wall time, real-time factor, and the ratios."""
    import statistics

    other = build_revision(rev)
    here = Path(__file__).resolve().parents[2]
    runs = {"this": [], rev: []}
    for _ in range(repeats):
        runs["this"].append(timed_execution(here, demo, condition, seed, perception, record))
        runs[rev].append(timed_execution(other, demo, condition, seed, perception, record))

    def summary(rs):
        walls = [r["wall_time_s"] for r in rs]
        return {"robot_time_s": rs[0]["robot_time_s"], "wall_time_s_best": min(walls),
                "wall_time_s_median": statistics.median(walls), "cpu_s_best": min(r["cpu_s"] for r in rs),
                "real_time_factor_best": rs[0]["robot_time_s"] / min(walls),
                **({"recording_s_best": min(r["recording_s"] for r in rs)}
                   if record and all(r.get("recording_s") is not None for r in rs) else {}),
                "outcome": {k: rs[0][k] for k in ("reason", "constraint_1", "constraint_2", "peak_force")}}

    this, that = summary(runs["this"]), summary(runs[rev])
    return {"repeats": repeats, "this": this, rev: that,
            "speedup_wall_best": that["wall_time_s_best"] / this["wall_time_s_best"],
            "speedup_cpu_best": that["cpu_s_best"] / this["cpu_s_best"],
            "real_time_factor_ratio": this["real_time_factor_best"] / that["real_time_factor_best"]}
