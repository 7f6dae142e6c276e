"""The virtual operator: the built-in demonstrator of the tube-mounting task.

A model of a human teleoperating the robot: per arm a hand pulls the master device of the bilateral
coupling (`dlomimic.core.BilateralCoupling`, C++) towards intended waypoints that move along
minimum-jerk paths at a human speed (`dlomimic.simulation.TeleopSession`); the operator never commands the
robot directly and feels the contact forces through the coupling. Like a human looking at the
scene through the head-mounted display, it reads the true tube shape from the simulator to choose
where to put its hands, and corrects a waypoint when the tube is not where it expected.

The grasp sequence is the paper's (Sec. IV-C, Fig. 6): left grasps; right grasps; left releases and
right manipulates the tube into constraint 1; right releases; right grasps again; left grasps;
right releases and re-grasps; left releases and right manipulates the tube into constraint 2;
right releases. One arm at a time grasps or manipulates. On the default "offset" testbed layout
(docs/simulation.md) the first insertion lays the tube straight along constraint 1's line, which
passes beside constraint 2; the second carries the tube across to constraint 2 and inserts it there
while it stays in constraint 1. During an insertion the hand lowers the
tube onto a wall top of the constraint, pushes it down (the recorded wrench shows the contact) and
slides it sideways in steps of at most 4 mm until it slips into the gap (up to three attempts, the
later ones aimed at the gap centre). A reflex of the hand model (HandParams.reflex_force) makes it
give way when the felt force rises sharply.

Where the operator grasps defines the markers (the paper applies them afterwards at the grasp
positions): `demo_scene(seed)` puts the SceneParams markers at the planned grasp arc lengths, and
the scene JSON goes into the recorded file. Every change of `constraint_status()` (checked every
0.25 s) is recorded too (`DemonstrationResult.constraint_events`, the `sim` attribute
`constraint_events` of the file), and the true tube centerline every 0.25 s (`sim/t`,
`sim/tube_centerline`), so which Manipulate inserted what can be read from the recording.

Units: metres, seconds, newtons; poses (7,) [x y z qw qx qy qz] in the robot base frame.
"""
from __future__ import annotations

import dataclasses
import json
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import simulator as _sim
from .._core import SafetyError, SimulationError, Status
from ..recording.state import drain_state_log, start_state_log
from ..recording.writer import DemonstrationWriter

#: The operator's actions, at DEBUG (`dlomimic demo record --verbose` shows them).
log = logging.getLogger(__name__)

__all__ = ["OperatorParams", "GraspEvent", "DemonstrationResult", "VirtualOperator", "demo_scene",
           "record_demonstration"]


@dataclass
class OperatorParams:
    """How the virtual operator behaves. Arc lengths along the tube [m] from its start (seg0)."""

    seed: int = 0  #: seeds the waypoint/timing variation [-]
    speed: float = 0.17  #: mean hand speed between waypoints [m/s] (human reaching: 0.1-0.5)
    variation: float = 0.004  #: standard deviation of the waypoint variation [m]
    timing_variation: float = 0.08  #: relative standard deviation of the movement durations [-]
    grasp_force: float = 100.0  #: gripper closing force [N]
    hover: float = 0.07  #: approach height above a grasp point [m]
    carry_height: float = 0.18  #: tube centre height above the table while carried [m]
    insert_depth: float = 0.015  #: how far below the wall top the hand aims when pushing in [m]
    # Grasp arc lengths (the markers): left outer, right outer (c1 side), right middle, right near c2.
    s_left: float = 1.025
    s_right_1: float = 0.225
    s_right_2: float = 0.625
    s_right_3: float = 0.715
    side_offset: float = 0.15  #: gripper distance from a constraint centre along the tube [m]


@dataclass(frozen=True)
class GraspEvent:
    """One grasp or release of the demonstration."""

    t: float  #: time [s]
    arm: str  #: 'left' / 'right'
    kind: str  #: 'grasp' / 'release'
    arc_length: float  #: grasp point [m] (measured by the fingers' contacts; release: the last one)


@dataclass
class DemonstrationResult:
    """Summary of a recorded virtual-operator demonstration."""

    path: str
    duration: float  #: recorded time [s]
    wall_time: float  #: recording wall time [s]
    samples: int
    constraints: list[bool]  #: constraint_status() at the end
    events: list[GraspEvent] = field(default_factory=list)
    #: Every change of constraint_status() during the recording (checked every 0.25 s): t [s] and
    #: both flags, {"t", "constraint_1", "constraint_2"}; the first entry is the status at t = 0.
    constraint_events: list[dict] = field(default_factory=list)
    file_size: int = 0  #: [bytes]

    @property
    def success(self) -> bool:
        return len(self.constraints) == 2 and all(self.constraints)


def demo_scene(params: OperatorParams | None = None, layout: str = "offset",
               overrides: dict | None = None) -> "_sim.SceneParams":
    """The default scene on the testbed layout `layout` (`dlomimic.simulation.CONSTRAINT_LAYOUTS`: "offset",
    the default, or "inline", both constraints on one line) with its markers at the operator's planned
    grasp arc lengths. `overrides`: SceneParams fields to change (e.g. {"tube_segments": 20} for the
    discretisation study, docs/performance.md), checked like `dlomimic scene --set`; the markers are
    the operator's and cannot be overridden."""
    from .scene import scene_params

    params = params or OperatorParams()
    overrides = dict(overrides or {})
    if "markers" in overrides:
        from .. import ParameterError

        raise ParameterError("demo_scene: the markers are the operator's planned grasps; they cannot be overridden")
    scene = scene_params(overrides, layout)
    default = list(scene.markers)
    arcs = sorted({round(params.s_right_1, 4), round(params.s_right_2, 4), round(params.s_right_3, 4),
                   round(params.s_left, 4)})
    markers = []
    for i, s in enumerate(arcs):
        src = default[i % len(default)]
        markers.append(_sim.TubeMarker(float(s), list(src.color_a), list(src.color_b)))
    scene.markers = markers
    return scene


def grasp_quaternion(tangent: np.ndarray) -> np.ndarray:
    """Gripper orientation holding the tube: x along the tube (the paper's n, pointing to +y of the
    base so both hands keep the same sense), z (approach) down, y = z x x (finger closing)."""
    n = np.array([tangent[0], tangent[1], 0.0])
    n /= np.linalg.norm(n)
    if n[1] < 0:
        n = -n
    z = np.array([0.0, 0.0, -1.0])
    y = np.cross(z, n)
    return _grasp_matrix_quaternion(np.column_stack([n, y, z]))


def _grasp_matrix_quaternion(R: np.ndarray) -> np.ndarray:
    """The quaternion [w x y z] of a grasp matrix with the arithmetic the virtual operator's
    demonstrations were recorded with: Shepperd's method choosing between the trace and the largest
    diagonal term (`so3.from_matrix` chooses among all four, as SciPy does). The two agree to
    rounding (1e-14, test_operator.py), but the last bit steers the contact-rich simulation
    elsewhere, and every committed result and the test fixtures come from demonstrations recorded
    with this one. It is the one quaternion conversion outside `so3`, kept for that reason only."""
    if np.trace(R) > 0:
        s = 2.0 * math.sqrt(1.0 + np.trace(R))
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.asarray(q)
    return q / np.linalg.norm(q)


class VirtualOperator:
    """Performs the whole task on `simulator` through a `TeleopSession`; every recorded block goes
    to `sink(block)` (e.g. DemonstrationWriter.append_block), and every 0.25 s the true tube
    centerline (N+1, 3), world frame [m], to `truth_sink(t, centerline)` (DemonstrationWriter.append_sim)."""

    def __init__(self, simulator: "_sim.Simulator", session: "_sim.TeleopSession",
                 params: OperatorParams | None = None,
                 sink: Callable[[dict], None] | None = None,
                 progress: Callable[[float], None] | None = None,
                 truth_sink: Callable[[float, np.ndarray], None] | None = None):
        self.sim = simulator
        self.session = session
        self.params = params or OperatorParams()
        self.rng = np.random.default_rng(self.params.seed)
        self.sink = sink
        self.truth_sink = truth_sink
        self.progress = progress
        self.events: list[GraspEvent] = []
        self.table_z = float(simulator.testbed_pose()[2])
        scene = simulator.params
        self.wall_top = self.table_z + scene.wall_height
        self.radius = scene.tube_radius
        self.gap = scene.wall_gap
        self.wall_thickness = scene.wall_thickness
        self.constraint = [np.asarray(simulator.constraint_pose(i, "base"))[:3] for i in range(2)]
        for i in range(2):
            # insert() holds the tube along the base y axis: the walls must run along it.
            qw, qz = np.asarray(simulator.constraint_pose(i, "base"))[[3, 6]]
            yaw = 2.0 * float(np.arctan2(qz, qw))
            if abs(yaw) > 0.05:
                from .. import ParameterError

                raise ParameterError(f"the virtual operator inserts into constraints whose walls run along "
                                     f"the robot's y axis (|yaw| <= 0.05 rad); constraint {i + 1} has yaw "
                                     f"{yaw:.3f} rad")
        status = [bool(v) for v in simulator.constraint_status()]
        self.constraint_events: list[dict] = [{"t": float(simulator.time), "constraint_1": status[0],
                                               "constraint_2": status[1]}]
        self._quat = {arm: np.asarray(session.pose(arm))[3:] for arm in ("left", "right")}
        self._held = {"left": 0.0, "right": 0.0}
        # Offset layout (c2 off c1's line by more than the gap): an insertion has no other
        # constraint holding the tube on its line, and c2 stands in the way of the carries. The
        # operator then lifts before carrying and aligns higher; on the inline layout it moves
        # directly, as the inline demonstrations committed under docs/results were recorded.
        self._free_ends = abs(self.constraint[1][0] - self.constraint[0][0]) > self.gap

    # ---- observing the scene (what a human sees) ---------------------------------------------
    def tube_point(self, s: float) -> tuple[np.ndarray, np.ndarray]:
        """Point and unit tangent of the tube axis at arc length s, base frame."""
        c = np.asarray(self.sim.tube_centerline("base"))
        seg = np.linalg.norm(np.diff(c, axis=0), axis=1)
        arc = np.concatenate([[0.0], np.cumsum(seg)])
        i = int(np.clip(np.searchsorted(arc, s) - 1, 0, len(seg) - 1))
        u = (s - arc[i]) / seg[i]
        tangent = (c[i + 1] - c[i]) / seg[i]
        return c[i] + u * (c[i + 1] - c[i]), tangent

    def tube_at_y(self, y: float) -> np.ndarray:
        """Point of the tube axis crossing the plane y = const (base frame), nearest to the middle."""
        c = np.asarray(self.sim.tube_centerline("base"))
        for i in range(len(c) - 1):
            a, b = c[i, 1] - y, c[i + 1, 1] - y
            if a == 0 or a * b < 0:
                u = a / (a - b) if a != b else 0.0
                return c[i] + u * (c[i + 1] - c[i])
        return c[int(np.argmin(np.abs(c[:, 1] - y)))]

    # ---- acting through the teleoperation coupling ------------------------------------------
    def _run(self, seconds: float) -> None:
        n = int(round(seconds * 1000.0))
        while n > 0:
            # Blocks of 0.25 s: the resolution of the recorded constraint events.
            block = self.session.run(min(n, 250), raise_on_fault=False)
            n -= len(block["t"])
            if self.sink is not None and len(block["t"]):
                self.sink(block)
            if len(block["t"]):
                t = float(block["t"][-1])  # the recording's clock
                self._note_constraints(t)
                if self.truth_sink is not None:
                    self.truth_sink(t, np.asarray(self.sim.tube_centerline("world")))
            if self.progress is not None and len(block["t"]):
                self.progress(float(block["t"][-1]))
            if self.session.status != Status.Ok:
                raise (SafetyError if self.session.status == Status.SafetyStop else SimulationError)(self.session.fault)

    def _note_constraints(self, t: float) -> None:
        status = [bool(v) for v in self.sim.constraint_status()]
        last = self.constraint_events[-1]
        if status != [last["constraint_1"], last["constraint_2"]]:
            self.constraint_events.append({"t": t, "constraint_1": status[0],
                                           "constraint_2": status[1]})
            self._log(f"constraints now {status}")

    def _jitter(self, scale: float = 1.0) -> np.ndarray:
        return self.rng.normal(0.0, self.params.variation * scale, 3)

    def move(self, arm: str, position, quat=None, speed: float | None = None, settle: float = 0.25,
             jitter: bool = True) -> None:
        """Moves the hand of `arm` to `position` (orientation `quat`, default: keep) at human speed."""
        position = np.asarray(position, dtype=float)
        if jitter:
            position = position + self._jitter()
        if quat is not None:
            self._quat[arm] = np.asarray(quat, dtype=float)
        start = np.asarray(self.session.intended_pose(arm))[:3]
        distance = float(np.linalg.norm(position - start))
        v = speed or self.params.speed
        duration = max(0.5, 1.875 * distance / v)  # min-jerk peak speed = 1.875 x mean speed
        duration *= float(np.exp(self.rng.normal(0.0, self.params.timing_variation)))
        self.session.move_to(arm, np.concatenate([position, self._quat[arm]]), duration)
        self._run(duration + settle)

    def _hand(self, arm: str) -> np.ndarray:
        """Where the hand of `arm` intends to be, base frame (3,) [m]."""
        return np.asarray(self.session.intended_pose(arm))[:3]

    def _log(self, text: str) -> None:
        log.debug("[operator t=%7.3f] %s", self.session.time, text)

    def look(self) -> None:
        """A pause: the operator looks at the scene before the next action (0.4-1.0 s)."""
        self._run(float(self.rng.uniform(0.4, 1.0)))

    def grasp(self, arm: str, s: float) -> float:
        """Approaches the tube at arc length s from above, closes the gripper, returns the measured
        grasp point [m]."""
        p = self.params
        self.look()
        point, tangent = self.tube_point(s)
        quat = grasp_quaternion(tangent)
        # The TCP sits between the pad centres; the pads reach 3 cm below it: keep them off the table.
        z = max(point[2], self.table_z + 0.037)
        self.move(arm, [point[0], point[1], z + p.hover], quat)
        point, tangent = self.tube_point(s)  # look again (the tube may have moved)
        z = max(point[2], self.table_z + 0.037)
        self.move(arm, [point[0], point[1], z], speed=0.08, jitter=False)
        self.session.set_gripper(arm, p.grasp_force)
        self._run(0.7)
        measured = float(self.session.grasp_point(arm))
        self._held[arm] = measured
        self.events.append(GraspEvent(self.session.time, arm, "grasp", measured))
        self._log(f"{arm} grasped at s = {measured:.3f} (planned {s:.3f})")
        return measured

    def release(self, arm: str, lift: float = 0.08) -> None:
        """Opens the gripper, waits and lifts the hand."""
        self.look()
        self.session.set_gripper(arm, 0.0)
        self._run(0.6)
        self.events.append(GraspEvent(self.session.time, arm, "release", self._held[arm]))
        self._log(f"{arm} released")
        self._held[arm] = 0.0
        here = np.asarray(self.session.intended_pose(arm))[:3]
        self.move(arm, here + [0.0, 0.0, lift], speed=0.15, jitter=False)

    def insert(self, arm: str, constraint: int, grip_y: float) -> bool:
        """Manipulates the held tube into constraint `constraint` (0 or 1), the hand at base y =
        grip_y: aligns the tube over the gap, lowers it onto a wall top, pushes and slides it
        sideways until it slips in; returns whether the constraint holds the tube."""
        p = self.params
        c = self.constraint[constraint]
        hand = np.asarray(self.session.intended_pose(arm))[:3]
        # The gap runs along the base y axis: hold the tube along it.
        self._quat[arm] = grasp_quaternion(np.array([0.0, 1.0, 0.0]))
        clear_z = self.wall_top + self.radius + 0.03
        if self._free_ends:
            # Nothing else holds the tube on the constraint's line: aligned from the usual height,
            # the tube sagged into the gap and the landing on a wall top dragged it out again.
            # Align higher, so that it crosses the constraint above the wall tops.
            clear_z += 0.04
        target_z = self.wall_top - p.insert_depth
        side = 1.0 if self.rng.random() < 0.5 else -1.0
        for attempt in range(3):
            # Align: the tube's crossing of the constraint's mid plane straight above the gap.
            for _ in range(2):
                crossing = self.tube_at_y(c[1])
                hand = hand + np.array([c[0] - crossing[0], 0.0, 0.0])
                self.move(arm, [hand[0], grip_y, clear_z], speed=0.1, jitter=False)
                hand = np.asarray(self.session.intended_pose(arm))[:3]
            # A human lowers the tube roughly over the gap: the first time it lands on a wall top,
            # the hand feels the contact, keeps pushing and slides it sideways into the gap.
            if self._free_ends and self.sim.constraint_status()[constraint]:
                miss = 0.0  # already in the gap: push it down where it is
            elif attempt == 0:
                miss = side * self.rng.uniform(0.95, 1.05) * (self.gap + self.wall_thickness) / 2
            else:
                miss = float(self.rng.normal(0.0, 0.002))
            x = hand[0] + miss
            self.move(arm, [x, grip_y, self.wall_top + self.radius + 0.005], speed=0.05, settle=0.1,
                      jitter=False)
            # Careful at the contact: slowly down to the push depth.
            self.move(arm, [x, grip_y, target_z], speed=0.012, settle=0.6, jitter=False)
            self._log(f"  attempt {attempt + 1}: pushing, wrench {np.round(self.session.wrench(arm)[:3], 1)} "
                      f"felt {np.round(self.session.feedback(arm)[:3], 1)}")
            for _ in range(12):
                if self.sim.constraint_status()[constraint]:
                    break
                crossing = self.tube_at_y(c[1])
                if crossing[2] < self.wall_top - self.radius:
                    break  # slipped down beside the walls: lift and try again
                x += float(np.clip(0.7 * (c[0] - crossing[0]), -0.004, 0.004))
                self.move(arm, [x, grip_y, target_z], speed=0.02, settle=0.15, jitter=False)
                self._log(f"  push: crossing {np.round(crossing, 3)} wrench {np.round(self.session.wrench(arm)[:3], 1)}")
            if self.sim.constraint_status()[constraint]:
                break
            hand = np.asarray(self.session.intended_pose(arm))[:3]
        self._run(0.5)
        ok = bool(self.sim.constraint_status()[constraint])
        self._log(f"{arm} insertion into constraint {constraint + 1}: {'in' if ok else 'NOT in'}")
        return ok

    # ---- the whole task ------------------------------------------------------------------------
    def perform(self) -> list[bool]:
        """The paper's grasp sequence; returns constraint_status() at the end."""
        p = self.params
        carry_z = self.table_z + p.carry_height
        c1, c2 = self.constraint
        y1 = c1[1] - p.side_offset  # right hand beside c1, outer side
        y2 = c2[1] + p.side_offset  # left hand beside c2, outer side
        # Offset layout: the carries lift the tube first, so that it does not drag across the walls
        # of constraint 2 (which stands between the start line and constraint 1's line) and stay
        # hooked there. The inline layout keeps the direct paths, so that its committed
        # demonstrations are reproduced.
        lift_first = self._free_ends
        self._run(0.5)
        # 1. left grasps at its outer marker and holds that end on constraint 1's line (x = c1's),
        #    beyond constraint 2: the first insertion lays the tube straight along that line, which
        #    passes beside constraint 2 on the offset layout (on the inline one it threads c2 too).
        self.grasp("left", p.s_left)
        if lift_first:
            self.move("left", self._hand("left") * [1.0, 1.0, 0.0] + [0.0, 0.0, carry_z])
        self.move("left", [c1[0], y2, carry_z])
        # 2. right grasps at its outer marker and brings it over constraint 1's outer side.
        self.grasp("right", p.s_right_1)
        if lift_first:
            self.move("right", self._hand("right") * [1.0, 1.0, 0.0] + [0.0, 0.0, carry_z])
        self.move("right", [c1[0], y1, carry_z])
        # 3. left releases; right manipulates the tube into constraint 1.
        self.release("left")
        self.move("left", [c1[0] - 0.15, y2, carry_z + 0.05])
        self.insert("right", 0, y1)
        # 4. right releases.
        self.release("right")
        # 5. right grasps again (middle marker) and lifts the middle a little, on constraint 1's line
        #    (on the offset layout the tube stays there, beside constraint 2, until both hands
        #    hold it high: let go above constraint 2, it could fall into it before the second
        #    Manipulate).
        self.grasp("right", p.s_right_2)
        here = np.asarray(self.session.intended_pose("right"))[:3]
        self.move("right", [c1[0], here[1], self.wall_top + 0.03])
        # 6. left grasps at its marker again and holds that end above the wall tops.
        self.grasp("left", p.s_left)
        self.move("left", [c1[0], y2, self.wall_top + 0.06])
        # 7. right releases and re-grasps closer to constraint 2.
        self.release("right", lift=0.05)
        self.grasp("right", p.s_right_3)
        if lift_first:
            # Both hands hold the tube: lift it clear of the walls, then carry it across to
            # constraint 2's line, one hand after the other; it spans constraint 2's gap, above it.
            clear_z = self.wall_top + self.radius + 0.03
            self.move("right", self._hand("right") * [1.0, 1.0, 0.0] + [0.0, 0.0, clear_z], speed=0.1,
                      jitter=False)
            self.move("left", [c2[0], y2, self.wall_top + 0.06], speed=0.1)
            self.move("right", [c2[0], self._hand("right")[1], clear_z], speed=0.1)
        # 8. left releases; right manipulates the tube into constraint 2.
        self.release("left")
        self.move("left", [c2[0] - 0.15, y2 + 0.05, carry_z + 0.05])
        grip = np.asarray(self.session.intended_pose("right"))[:3]
        self.insert("right", 1, grip[1])
        # 9. right releases; both hands back up.
        self.release("right")
        self._run(1.0)
        return [bool(v) for v in self.sim.constraint_status()]


def record_demonstration(path, seed: int = 0, params: OperatorParams | None = None,
                         progress: Callable[[float], None] | None = None, overwrite: bool = False,
                         layout: str = "offset", scene_overrides: dict | None = None) -> DemonstrationResult:
    """Records a virtual-operator demonstration to the HDF5 file `path` (DemonstrationWriter: an
    existing `path` is refused unless `overwrite`) on the testbed layout `layout` ("offset", the
    default, or "inline": `dlomimic.simulation.CONSTRAINT_LAYOUTS`), with the SceneParams fields
    `scene_overrides` changed (`demo_scene`)."""
    import os

    params = dataclasses.replace(params or OperatorParams(), seed=seed)
    scene = demo_scene(params, layout, scene_overrides)
    simulator = _sim.Simulator(scene)
    # A hand pushes moderately: at most 40 N (the robot's safety stop is at 80 N).
    session = _sim.TeleopSession(simulator, hand=_sim.HandParams(max_force=40.0), seed=seed)
    start = time.perf_counter()
    nodes = len(np.asarray(simulator.tube_centerline("world")))
    # The simulator state for dlomimic.simulation.render (sim_state/), drained with every block (0.25 s).
    state = start_state_log(simulator, drain_interval=0.25)
    with DemonstrationWriter(path, json.dumps(scene.to_dict(), sort_keys=True), overwrite=overwrite,
                             centerline_nodes=nodes, **state) as writer:
        def sink(block: dict) -> None:
            writer.append_block(block)
            drain_state_log(simulator, writer)

        operator = VirtualOperator(simulator, session, params, sink=sink,
                                   progress=progress, truth_sink=writer.append_sim)
        status = operator.perform()
        writer.set_sim_attrs(constraint_1=bool(status[0]), constraint_2=bool(status[1]),
                             events=json.dumps([dataclasses.asdict(e) for e in operator.events]),
                             constraint_events=json.dumps(operator.constraint_events))
        samples = writer.samples_written
    wall = time.perf_counter() - start
    return DemonstrationResult(path=str(path), duration=samples / 1000.0, wall_time=wall,
                               samples=samples, constraints=status, events=operator.events,
                               constraint_events=operator.constraint_events,
                               file_size=os.path.getsize(path))
