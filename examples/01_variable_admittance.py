"""Variable admittance against a rigid wall that is 1 cm off the demonstration.

The demonstrated reference moves the end-effector down onto a wall (the plane z = 0), presses it
with 5 N and slides 10 cm along x. At execution the wall is 1 cm higher (a positioning error, as
in the paper's Sec. IV-B), modelled as a stiff spring (20 kN/m) acting on an ideally
position-controlled end-effector. The haptic primitive runs once with the paper's condition
"zero" (constant admittance) and once with "normal" (Table I), each with eq. (1) as written
(form "paper": it lags the moving reference by about (d/k) v) and with the tracking form, and
prints the peak contact force, the tracking error and the execution time; it saves a plot of e,
the stiffness along e, tau and the wall force.

    python examples/01_variable_admittance.py [--out DIR] [--quick]

The wall model is Python, so this example steps the primitive from Python (one call per
millisecond); the production loop does the same in C++.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import dlomimic  # noqa: E402

DT = 0.001            # control and demonstration period [s]
WALL_STIFFNESS = 2e4  # [N/m]
WALL_OFFSET = 0.01    # the wall at execution is this much higher than in the demonstration [m]
PRESS_FORCE = 5.0     # demonstrated contact force [N]


def demonstration(quick: bool) -> dlomimic.core.Trajectory:
    """Approach from 5 cm above the wall at 5 cm/s, press, slide 10 cm along x at 5 cm/s."""
    scale = 0.5 if quick else 1.0
    approach = np.linspace(0.05, -PRESS_FORCE / WALL_STIFFNESS, int(1000 * scale))
    slide = np.linspace(0.0, 0.10 * scale, int(2000 * scale))
    z = np.concatenate([approach, np.full(slide.size, approach[-1])])
    x = np.concatenate([np.zeros(approach.size), slide])
    T = z.size
    poses = np.column_stack([0.5 + x, np.zeros(T), z, np.ones(T), np.zeros((T, 3))])
    # In the demonstration the wall (at z = 0) pushed up on the end-effector once touched.
    wrenches = np.zeros((T, 6))
    wrenches[:, 2] = WALL_STIFFNESS * np.maximum(0.0, -z)
    return dlomimic.core.Trajectory(poses, wrenches, DT)


def run(condition: str, form: str, trajectory: dlomimic.core.Trajectory) -> dict:
    gains = dlomimic.AdmittanceParams.paper(condition)
    params = dlomimic.AdmittanceParams(p_m=gains.p_m, p_d=gains.p_d, p_k=gains.p_k, form=form)
    primitive = dlomimic.HapticPrimitive(trajectory, params, dlomimic.TimeWarp())
    wall = WALL_OFFSET
    wrench = np.zeros(6)
    forces = []
    pose = primitive.pose
    while not primitive.finished:
        # The external wrench ON the end-effector: the wall pushes up when penetrated.
        wrench[2] = WALL_STIFFNESS * max(0.0, wall - pose[2])
        forces.append(wrench[2])
        pose = primitive.step(wrench, DT)
    log = primitive.log
    return dict(condition=condition, form=form, log=log, force=np.array(forces), params=params)


def report(result: dict) -> None:
    log = result["log"]
    print(f"{result['condition']:>6}/{result['form']:<8}: peak force {result['force'].max():6.2f} N, "
          f"max |e| {1000 * log['e_norm'].max():5.1f} mm, final |e| {1000 * log['e_norm'][-1]:5.1f} mm, "
          f"min k along e {log['k'].min():5.1f} N/m, time {log['time'][-1]:5.2f} s "
          f"(reference {len(result['trajectory']) * DT - DT:4.2f} s)")


def plot(results: list, path: Path) -> None:
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    colours = {"zero": "tab:blue", "normal": "tab:orange"}
    styles = {"paper": "-", "tracking": "--"}
    for result in results:
        log, name = result["log"], f"{result['condition']}/{result['form']}"
        style = dict(color=colours[result["condition"]], linestyle=styles[result["form"]])
        axes[0].plot(log["time"], 1000 * log["e_norm"], label=f"{name}: |e|", **style)
        axes[1].plot(log["time"], log["k"], label=name, **style)
        axes[2].plot(log["time"], log["tau"], label=name, **style)
        axes[3].plot(log["time"], result["force"], label=name, **style)
    axes[0].set_ylabel("error [mm]")
    axes[1].set_ylabel("k along e [N/m]")
    axes[2].set_ylabel("tau [samples]")
    axes[3].set_ylabel("wall force f_z [N]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True)
        ax.legend(fontsize=8)
    fig.suptitle("Variable admittance, wall 1 cm off the demonstration")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out"), help="output directory (default out/)")
    parser.add_argument("--quick", action="store_true", help="a shorter reference (for the tests)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    trajectory = demonstration(args.quick)
    results = []
    for form in ("paper", "tracking"):
        for condition in ("zero", "normal"):
            result = run(condition, form, trajectory)
            result["trajectory"] = trajectory
            report(result)
            results.append(result)
    path = args.out / "01_variable_admittance.png"
    plot(results, path)
    print(f"plot: {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
