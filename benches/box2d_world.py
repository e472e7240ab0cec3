"""The world2d tool-use world written again in plain Python on Box2D (pybox2d), for comparison.

This is the reference side of ``benches/compare_box2d.py``: a straightforward port of the
Rust crate ``crates/world2d`` (rapier2d) to Python and Box2D 2.3, written the way a
researcher would write it. It is not made slow on purpose, and it is not tuned either: plain
Python floats and tuples, one Box2D world per manipulation, no caching, no vectorisation.

What is mirrored (all lengths in world units, y up, O the origin):

- a 30 x 30 domain with static walls 1 unit thick just outside +-15, no gravity;
- the target, a disc of radius 0.5 (density 1), and the tool, an L of two boxes (density 10):
  arm x in [0, 5], y in [-0.25, 0.25] and hook x in [4.5, 5], y in [0.25, 2.25] in its
  construction frame, centred on their area centroid; friction 1, restitution 0, linear and
  angular damping 20 (floor friction) on the passive body, bullets (continuous collision) on;
- picking locations M1 (handle end), M2 (middle of the arm), M3 (hook tip), the target's
  centre and home (O); goal circle of radius 3 and interaction range of radius 10 at O;
- the 11 actions (10 in Tool-Centered), the rope that keeps the selected location within 10
  of O, the six coordinate frames with their degenerate-case fallbacks;
- physical execution: the driven body is given the velocity that reaches the next pose of
  its path in each 1/60 s substep (no point travels more than 0.25 per substep), then the
  world settles for up to 8 steps and all velocities are cleared. As in the Rust crate the
  state between actions is just the two poses, so every manipulation builds a fresh world;
- scenario sampling with rejection, action noise 0.1, reward 10 on success, 100-step limit,
  and the 11-dimensional distance sensor, computed after every step.

Run it on its own for a quick look::

    /tmp/venv-box2d/bin/python benches/box2d_world.py --steps 2000
"""

from __future__ import annotations

import argparse
import math
import random
import time
from dataclasses import dataclass

from Box2D import b2FixtureDef, b2PolygonShape, b2World

Vec = tuple[float, float]

# --- Geometry -------------------------------------------------------------------------------

DOMAIN_HALF = 15.0
TARGET_RADIUS = 0.5
GOAL_RADIUS = 3.0
RANGE_RADIUS = 10.0
# Extension-of-Reach targets have their centre between these distances from O.
OUTSIDE_MIN = RANGE_RADIUS + TARGET_RADIUS
OUTSIDE_MAX = 12.0
# Minimum gap between target and tool in a start configuration.
CLEARANCE = 0.05
# A picking location counts as inside the range up to this slack.
RANGE_SLACK = 1e-3

# Tool shapes in the construction frame: (centre, half extents) of arm and hook.
_ARM = ((2.5, 0.0), (2.5, 0.25))
_HOOK = ((4.75, 1.25), (0.25, 1.0))
_ARM_AREA = 4 * _ARM[1][0] * _ARM[1][1]
_HOOK_AREA = 4 * _HOOK[1][0] * _HOOK[1][1]
CENTROID: Vec = (
    (_ARM_AREA * _ARM[0][0] + _HOOK_AREA * _HOOK[0][0]) / (_ARM_AREA + _HOOK_AREA),
    (_ARM_AREA * _ARM[0][1] + _HOOK_AREA * _HOOK[0][1]) / (_ARM_AREA + _HOOK_AREA),
)
# The tool's boxes in its body frame (origin at the centroid).
TOOL_RECTS: list[tuple[Vec, Vec]] = [
    ((c[0] - CENTROID[0], c[1] - CENTROID[1]), half) for c, half in (_ARM, _HOOK)
]
# Picking locations M1, M2, M3 in the body frame.
TOOL_POINTS: list[Vec] = [
    (p[0] - CENTROID[0], p[1] - CENTROID[1]) for p in ((0.25, 0.0), (2.5, 0.0), (4.75, 2.0))
]

# --- Physics --------------------------------------------------------------------------------

DT = 1.0 / 60.0
VELOCITY_ITERATIONS = 8
POSITION_ITERATIONS = 3
MAX_SUBSTEP_TRAVEL = 0.25
FLOOR_DAMPING = 20.0
CONTACT_FRICTION = 1.0
REST_SPEED = 0.05
MAX_SETTLE_SUBSTEPS = 8
TOOL_DENSITY = 10.0
TARGET_DENSITY = 1.0
WALL_THICKNESS = 1.0

# --- Actions and scenarios ------------------------------------------------------------------

HOME, TARGET, M1, M2, M3 = range(5)  # selectable locations; also the one-hot order
ROTATE_NEG, ROTATE_POS, MOVE1_POS, MOVE1_NEG, MOVE2_POS, MOVE2_NEG = range(6)
SCENARIOS = ("single-object", "extension-of-reach", "tool-centered")
FRAMES = ("world", "tool-fixpoint", "target-tool-goal", "tool-centroid", "target-tool", "goal-tool")


@dataclass
class Pose:
    """Position of a body's reference point (disc centre, tool centroid) and its angle."""

    x: float
    y: float
    angle: float

    def apply(self, local: Vec) -> Vec:
        """Maps a body-frame point into the world."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        return (self.x + c * local[0] - s * local[1], self.y + s * local[0] + c * local[1])

    def inverse_apply(self, world: Vec) -> Vec:
        """Maps a world point into the body frame."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        dx, dy = world[0] - self.x, world[1] - self.y
        return (c * dx + s * dy, -s * dx + c * dy)


def rotate(v: Vec, angle: float) -> Vec:
    """``v`` rotated by ``angle`` radians."""
    c, s = math.cos(angle), math.sin(angle)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1])


def perp(v: Vec) -> Vec:
    """``v`` rotated by +90 degrees."""
    return (-v[1], v[0])


def direction(v: Vec) -> Vec | None:
    """``v / |v|``, or ``None`` when ``v`` is too short to define a direction."""
    length = math.hypot(v[0], v[1])
    return (v[0] / length, v[1] / length) if length > 1e-6 else None


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped into (-pi, pi]."""
    a = (angle + math.pi) % math.tau - math.pi
    return a + math.tau if a <= -math.pi else a


def tool_points(tool: Pose) -> list[Vec]:
    """World positions of M1, M2, M3."""
    return [tool.apply(p) for p in TOOL_POINTS]


def tool_corners(tool: Pose) -> list[Vec]:
    """World positions of the tool's eight box corners."""
    return [
        tool.apply((c[0] + sx * h[0], c[1] + sy * h[1]))
        for c, h in TOOL_RECTS
        for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]


def distance_to_tool(tool: Pose, point: Vec) -> float:
    """Distance from a world point to the tool's outline (0 inside)."""
    lx, ly = tool.inverse_apply(point)
    return min(
        math.hypot(max(abs(lx - c[0]) - h[0], 0.0), max(abs(ly - c[1]) - h[1], 0.0))
        for c, h in TOOL_RECTS
    )


def frame_axes(frame: str, target: Vec, tool: Pose) -> tuple[Vec, Vec]:
    """The two unit axes of a coordinate frame (the directions of the move actions)."""
    tool_x = rotate((1.0, 0.0), tool.angle)
    cx, cy = tool.x, tool.y
    m1, m2, m3 = tool_points(tool)
    handle_to_hook = (m3[0] - m1[0], m3[1] - m1[1])
    first: Vec | None
    second: Vec | None
    if frame == "world":
        first, second = (1.0, 0.0), (0.0, 1.0)
    elif frame == "tool-fixpoint":
        first, second = tool_x, perp(tool_x)
    elif frame == "target-tool-goal":
        first, second = direction((target[0] - cx, target[1] - cy)), direction((-cx, -cy))
    elif frame == "tool-centroid":
        first = direction((m2[0] - cx, m2[1] - cy))
        second = perp(first) if first is not None else None
    elif frame == "target-tool":
        first, second = direction((target[0] - cx, target[1] - cy)), direction(handle_to_hook)
    elif frame == "goal-tool":
        first, second = direction((-cx, -cy)), direction(handle_to_hook)
    else:
        raise ValueError(f"unknown frame {frame!r}; expected one of {', '.join(FRAMES)}")
    if first is None:
        first = tool_x
    if second is None:
        second = perp(first)
    return first, second


@dataclass
class Motion:
    """A translation by ``delta`` (when ``pivot`` is None) or a rotation about ``pivot``."""

    delta: Vec = (0.0, 0.0)
    pivot: Vec | None = None
    angle: float = 0.0

    def pose_at(self, start: Pose, s: float) -> Pose:
        """The driven body's pose at fraction ``s`` of the motion."""
        if self.pivot is None:
            return Pose(start.x + s * self.delta[0], start.y + s * self.delta[1], start.angle)
        px, py = self.pivot
        rx, ry = rotate((start.x - px, start.y - py), s * self.angle)
        return Pose(px + rx, py + ry, start.angle + s * self.angle)

    def substeps(self, start: Pose, driven_is_tool: bool) -> int:
        """Substeps so that no point of the driven body travels more than 0.25 per substep."""
        if self.pivot is None:
            travel = math.hypot(*self.delta)
        else:
            px, py = self.pivot
            if driven_is_tool:
                reach = max(math.hypot(x - px, y - py) for x, y in tool_corners(start))
            else:
                reach = math.hypot(start.x - px, start.y - py) + TARGET_RADIUS
            travel = reach * abs(self.angle)
        return max(1, math.ceil(travel / MAX_SUBSTEP_TRAVEL))


def path_is_clear(target: Pose, tool: Pose, driven_is_tool: bool, motion: Motion, n: int) -> bool:
    """Whether every substep pose keeps more than a substep's travel (+0.05) from everything.

    The same free-space test as ``world2d``'s physics module: such a motion cannot touch the
    other body or a wall, so its outcome is the end of its path.
    """
    safe = MAX_SUBSTEP_TRAVEL + 0.05
    start = tool if driven_is_tool else target
    for k in range(n + 1):
        pose = motion.pose_at(start, k / n)
        t, m = (target, pose) if driven_is_tool else (pose, tool)
        if distance_to_tool(m, (t.x, t.y)) - TARGET_RADIUS <= safe:
            return False
        if driven_is_tool:
            if any(max(abs(x), abs(y)) >= DOMAIN_HALF - safe for x, y in tool_corners(m)):
                return False
        elif max(abs(t.x), abs(t.y)) >= DOMAIN_HALF - TARGET_RADIUS - safe:
            return False
    return True


def execute(
    target: Pose, tool: Pose, driven_is_tool: bool, motion: Motion, shortcut: bool = False
) -> tuple[Pose, Pose, bool]:
    """Runs ``motion`` of one body in a fresh Box2D world built from the two poses.

    Returns the resting poses of target and tool and whether they touched at any substep.
    With ``shortcut``, contact-free motions skip the engine as in ``world2d``.
    """
    if shortcut:
        start = tool if driven_is_tool else target
        if path_is_clear(target, tool, driven_is_tool, motion, motion.substeps(start, driven_is_tool)):
            end = motion.pose_at(start, 1.0)
            end = Pose(end.x, end.y, wrap_angle(end.angle))
            return (target, end, False) if driven_is_tool else (end, tool, False)
    world = b2World(gravity=(0.0, 0.0))
    reach = DOMAIN_HALF + WALL_THICKNESS / 2
    span = DOMAIN_HALF + WALL_THICKNESS
    half = WALL_THICKNESS / 2
    world.CreateStaticBody(
        fixtures=[
            b2FixtureDef(shape=b2PolygonShape(box=(hx, hy, center, 0.0)), friction=CONTACT_FRICTION)
            for center, hx, hy in (
                ((reach, 0.0), half, span),
                ((-reach, 0.0), half, span),
                ((0.0, reach), span, half),
                ((0.0, -reach), span, half),
            )
        ]
    )
    # Floor friction acts on the passive body only. Box2D damps velocities *before* it
    # integrates positions (rapier after), so a damped driven body would fall short of each
    # pose it is sent to; its damping is irrelevant in rapier and is left out here.
    target_damping = FLOOR_DAMPING if driven_is_tool else 0.0
    tool_damping = 0.0 if driven_is_tool else FLOOR_DAMPING
    target_body = world.CreateDynamicBody(
        position=(target.x, target.y),
        angle=target.angle,
        linearDamping=target_damping,
        angularDamping=target_damping,
        bullet=True,
    )
    target_body.CreateCircleFixture(
        radius=TARGET_RADIUS, density=TARGET_DENSITY, friction=CONTACT_FRICTION, restitution=0.0
    )
    tool_body = world.CreateDynamicBody(
        position=(tool.x, tool.y),
        angle=tool.angle,
        linearDamping=tool_damping,
        angularDamping=tool_damping,
        bullet=True,
    )
    for center, (hx, hy) in TOOL_RECTS:
        tool_body.CreatePolygonFixture(
            box=(hx, hy, center, 0.0),
            density=TOOL_DENSITY,
            friction=CONTACT_FRICTION,
            restitution=0.0,
        )
    driven, passive = (tool_body, target_body) if driven_is_tool else (target_body, tool_body)

    def touching() -> bool:
        return any(
            edge.other == tool_body and edge.contact.touching for edge in target_body.contacts
        )

    start = tool if driven_is_tool else target
    n = motion.substeps(start, driven_is_tool)
    touched = False
    for k in range(1, n + 1):
        goal = motion.pose_at(start, k / n)
        pos = driven.position
        driven.linearVelocity = ((goal.x - pos.x) / DT, (goal.y - pos.y) / DT)
        driven.angularVelocity = wrap_angle(goal.angle - driven.angle) / DT
        world.Step(DT, VELOCITY_ITERATIONS, POSITION_ITERATIONS)
        touched = touched or touching()
    for _ in range(MAX_SETTLE_SUBSTEPS):
        driven.linearVelocity = (0.0, 0.0)
        driven.angularVelocity = 0.0
        if passive.linearVelocity.length < REST_SPEED and abs(passive.angularVelocity) < REST_SPEED:
            break
        world.Step(DT, VELOCITY_ITERATIONS, POSITION_ITERATIONS)
        touched = touched or touching()
    for body in (driven, passive):
        body.linearVelocity = (0.0, 0.0)
        body.angularVelocity = 0.0
    t, m = target_body.position, tool_body.position
    return Pose(t.x, t.y, target_body.angle), Pose(m.x, m.y, tool_body.angle), touched


# --- Start states ---------------------------------------------------------------------------


def task_is_valid(target: Pose, tool: Pose) -> bool:
    """Both objects inside the walls, not overlapping, a tool location inside the range."""
    inner = DOMAIN_HALF - TARGET_RADIUS
    if max(abs(target.x), abs(target.y)) > inner:
        return False
    if any(max(abs(x), abs(y)) > DOMAIN_HALF for x, y in tool_corners(tool)):
        return False
    if distance_to_tool(tool, (target.x, target.y)) < TARGET_RADIUS + CLEARANCE:
        return False
    return any(math.hypot(x, y) <= RANGE_RADIUS for x, y in tool_points(tool))


def uniform_in_annulus(rng: random.Random, r_min: float, r_max: float) -> Vec:
    """A point uniform by area in r_min <= |p| <= r_max."""
    r = math.sqrt(r_min * r_min + rng.random() * (r_max * r_max - r_min * r_min))
    return rotate((r, 0.0), rng.uniform(-math.pi, math.pi))


def sample_task(scenario: str, rng: random.Random) -> tuple[Pose, Pose]:
    """Draws (target, tool) start poses for a scenario by rejection sampling."""
    r_min, r_max = (
        (OUTSIDE_MIN, OUTSIDE_MAX)
        if scenario == "extension-of-reach"
        else (GOAL_RADIUS, RANGE_RADIUS - TARGET_RADIUS)
    )
    while True:
        tool = Pose(*uniform_in_annulus(rng, 0.0, RANGE_RADIUS), rng.uniform(-math.pi, math.pi))
        target = Pose(*uniform_in_annulus(rng, r_min, r_max), rng.uniform(-math.pi, math.pi))
        if task_is_valid(target, tool):
            return target, tool


# --- The environment ------------------------------------------------------------------------


@dataclass
class StepResult:
    """What one step did."""

    reward: float
    terminated: bool
    truncated: bool
    touched: bool


class Box2DWorld:
    """One tool-use world on Box2D, an episode at a time (same rules as ``world2d::World``)."""

    def __init__(
        self,
        scenario: str = "extension-of-reach",
        frame: str = "target-tool-goal",
        seed: int = 0,
        goal_reward: float = 10.0,
        action_noise: float = 0.1,
        max_steps: int = 100,
        shortcut: bool = False,
    ) -> None:
        if scenario not in SCENARIOS:
            raise ValueError(
                f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}"
            )
        if frame not in FRAMES:
            raise ValueError(f"unknown frame {frame!r}; expected one of {', '.join(FRAMES)}")
        self.scenario = scenario
        self.frame = frame
        self.goal_reward = goal_reward
        self.action_noise = action_noise
        self.max_steps = max_steps
        self.shortcut = shortcut
        self.target_pickable = scenario != "tool-centered"
        self.selections = [HOME, TARGET, M1, M2, M3] if self.target_pickable else [HOME, M1, M2, M3]
        self.n_actions = len(self.selections) + 6
        self.rng = random.Random(seed)
        self.reset()

    def reset(self) -> list[float]:
        """Starts a new episode from a sampled start state; returns the distance sensor."""
        self.target, self.tool = sample_task(self.scenario, self.rng)
        self.selected = HOME
        self.steps = 0
        self.contacted = False
        return self.distances()

    def location(self, loc: int) -> Vec:
        """World position of a picking location."""
        if loc == HOME:
            return (0.0, 0.0)
        if loc == TARGET:
            return (self.target.x, self.target.y)
        return self.tool.apply(TOOL_POINTS[loc - M1])

    def step(self, action: int) -> StepResult:
        """Executes one action index (selections first, then the six manipulations)."""
        if not 0 <= action < self.n_actions:
            raise ValueError(f"action {action} out of range 0..{self.n_actions}")
        if self.rng.random() < self.action_noise:
            action = self.rng.randrange(self.n_actions)
        touched = False
        if action < len(self.selections):
            loc = self.selections[action]
            x, y = self.location(loc)
            if loc == HOME or math.hypot(x, y) <= RANGE_RADIUS + RANGE_SLACK:
                self.selected = loc
        elif self.selected != HOME:
            touched = self.manipulate(action - len(self.selections))
        self.steps += 1
        self.contacted = self.contacted or touched
        terminated = math.hypot(self.target.x, self.target.y) <= GOAL_RADIUS
        return StepResult(
            reward=self.goal_reward if terminated else 0.0,
            terminated=terminated,
            truncated=not terminated and self.steps >= self.max_steps,
            touched=touched,
        )

    def manipulate(self, manipulation: int) -> bool:
        """Moves or rotates the selected object physically; True if tool and target touched."""
        pivot = self.location(self.selected)
        if manipulation in (ROTATE_NEG, ROTATE_POS):
            sign = 1.0 if manipulation == ROTATE_POS else -1.0
            motion = Motion(pivot=pivot, angle=sign * math.pi / 4)
        else:
            axes = frame_axes(self.frame, (self.target.x, self.target.y), self.tool)
            axis = axes[0] if manipulation in (MOVE1_POS, MOVE1_NEG) else axes[1]
            sign = 1.0 if manipulation in (MOVE1_POS, MOVE2_POS) else -1.0
            ex, ey = pivot[0] + sign * axis[0], pivot[1] + sign * axis[1]
            length = math.hypot(ex, ey)
            if length > RANGE_RADIUS:  # the rope to O
                ex, ey = ex * RANGE_RADIUS / length, ey * RANGE_RADIUS / length
            motion = Motion(delta=(ex - pivot[0], ey - pivot[1]))
        self.target, self.tool, touched = execute(
            self.target, self.tool, self.selected != TARGET, motion, self.shortcut
        )
        return touched

    def distances(self) -> list[float]:
        """The distance sensor (|M1T|, |M2T|, |M3T|, |M1O|, |M2O|, |M3O|, one-hot location)."""
        tx, ty = self.target.x, self.target.y
        points = tool_points(self.tool)
        s = [math.hypot(x - tx, y - ty) for x, y in points] + [math.hypot(x, y) for x, y in points]
        one_hot = [0.0] * 5
        one_hot[self.selected] = 1.0
        return s + one_hot


@dataclass
class RolloutStats:
    """Summary of a random-policy run."""

    episodes: int
    steps: int
    success_rate: float
    contact_rate: float
    mean_episode_length: float
    env_steps_per_s: float
    wall_seconds: float


def random_rollout(
    scenario: str, frame: str, min_steps: int, seed: int, shortcut: bool = False
) -> RolloutStats:
    """Runs whole episodes of the uniform random policy until they add up to ``min_steps`` steps."""
    policy = random.Random(seed + 1_000_003)
    start = time.perf_counter()
    world = Box2DWorld(scenario, frame, seed, shortcut=shortcut)  # draws the first episode's start state
    episodes = steps = successes = contacts = 0
    while steps < min_steps:
        while True:
            result = world.step(policy.randrange(world.n_actions))
            world.distances()
            steps += 1
            if result.terminated or result.truncated:
                break
        episodes += 1
        successes += result.terminated
        contacts += world.contacted
        world.reset()
    wall = time.perf_counter() - start
    n = max(episodes, 1)
    return RolloutStats(
        episodes=episodes,
        steps=steps,
        success_rate=successes / n,
        contact_rate=contacts / n,
        mean_episode_length=steps / n,
        env_steps_per_s=steps / max(wall, 1e-9),
        wall_seconds=wall,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="extension-of-reach", choices=SCENARIOS)
    parser.add_argument("--frame", default="target-tool-goal", choices=FRAMES)
    parser.add_argument("--steps", type=int, default=2000, help="at least this many steps")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(random_rollout(args.scenario, args.frame, args.steps, args.seed))


if __name__ == "__main__":
    main()
