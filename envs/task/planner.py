"""A search-based footstep planner for a robot's feet on a 2-D occupancy grid (numpy only).

State: the stance foot (side, x, y, yaw). Action: where the swing foot lands, relative to the stance foot, from
a fixed lattice of feasible steps sized from the robot's spec (``Lattice.for_robot``). Cost per step:
1 + ``turn_cost`` |dyaw| + ``distance_cost`` |displacement|. Heuristic: the number of steps still needed by
distance and by heading, each a lower bound since a step moves the stance foot at most ``Lattice.max_reach``
and turns it at most ``Lattice.max_turn`` (admissible, scaled by the minimum step cost of 1).

Heuristic distances are shortest 8-connected grid paths around the obstacles (a Dijkstra field from the goal,
computed once per query and scaled by 1/1.09 to stay below the Euclidean length), so the search does not
stall behind obstacles.

Search: weighted A* with inflation epsilon, then repeated with smaller epsilon (3 -> 2 -> 1.5 -> 1) while an
expansion budget lasts, pruning by the best cost so far and keeping the cheapest plan: an anytime refinement
in the spirit of ARA* (each pass restarts rather than reusing the previous pass's inconsistent states). The
budget is counted in expansions, not seconds, so plans are reproducible bit for bit.

Feet are the spec's ``foot_size`` rectangles (JVRC-1: 0.20 x 0.10 m); each placement, inflated by ``margin``,
must not touch an occupied cell.
The plan starts with the robot's two standing feet, and ends with both feet side by side at the goal pose.
Sides: -1 right, +1 left. Frames: x forward, y left, yaw about z, metres and radians.
"""

from __future__ import annotations

import functools
import heapq
import itertools
from dataclasses import dataclass

import numpy as np

from envs.robot.spec import RobotSpec

MAX_TURN = 0.40
"""rad, the largest heading change of one step of a plan (every robot's lattice)."""


@dataclass
class Lattice:
    """Swing-foot placements relative to the stance foot (its frame; lateral towards the swing foot's side), m
    and rad. ``Lattice.for_robot`` sizes one from a spec."""

    forward: tuple[float, ...]
    separation: tuple[float, ...]
    turn: tuple[float, ...] = (-0.4, -0.2, 0.0, 0.2, 0.4)
    # continuous bounds that any step of a plan (including the final alignment steps) must respect
    forward_range: tuple[float, float] = (-0.10, 0.30)
    separation_range: tuple[float, float] = (0.12, 0.30)
    max_turn: float = MAX_TURN

    @classmethod
    def for_robot(cls, robot: RobotSpec) -> Lattice:
        """The lattice of ``robot``'s walking steps: forward moves in fractions of its step length (-0.4 to 1.2),
        separations about twice its spread in fractions of its foot width (-1.2 to +0.6). JVRC-1 (step 0.25 m,
        spread 0.12 m, feet 0.10 m wide): forward -0.10 to 0.30 m, separations 0.12 to 0.30 m.

        Raises:
            ValueError: The robot's standing feet lie outside the separation range (the plan's last alignment
                steps could not reach them).
        """
        step, middle, width = robot.steps.step_length, 2 * robot.steps.spread, robot.foot_size[1]

        def sized(base: float, factors: tuple[float, ...], unit: float) -> tuple[float, ...]:
            return tuple(round(base + f * unit, 6) for f in factors)

        lattice = cls(
            forward=sized(0.0, (-0.4, 0.2, 0.6, 1.0), step),
            separation=sized(middle, (-0.8, -0.2, 0.4), width),
            forward_range=sized(0.0, (-0.4, 1.2), step),  # type: ignore[arg-type]
            separation_range=sized(middle, (-1.2, 0.6), width),  # type: ignore[arg-type]
        )
        stance = 2 * robot.stance_half_width
        if not lattice.separation_range[0] <= stance <= lattice.separation_range[1]:
            raise ValueError(
                f"robot {robot.name}: standing feet {stance:g} m apart lie outside the planner's separation range "
                f"{lattice.separation_range} (2 x steps.spread -1.2 / +0.6 foot widths); bring spread nearer "
                "stance_half_width"
            )
        return lattice

    @functools.cached_property
    def max_reach(self) -> float:
        """Largest displacement between consecutive footprints (m)."""
        return float(np.hypot(max(abs(v) for v in self.forward_range), self.separation_range[1]))

    def actions(self) -> np.ndarray:
        """(A, 3) of (forward, separation, turn)."""
        return np.array(list(itertools.product(self.forward, self.separation, self.turn)))


@dataclass
class Grid:
    """Occupancy grid: ``occupied[i, j]`` covers x in [x0 + i r, x0 + (i + 1) r), y likewise with j."""

    origin: tuple[float, float]
    resolution: float
    occupied: np.ndarray  # (nx, ny) bool

    @classmethod
    def empty(cls, x_range=(-1.0, 3.5), y_range=(-3.0, 3.0), resolution: float = 0.05) -> Grid:
        nx = int(round((x_range[1] - x_range[0]) / resolution))
        ny = int(round((y_range[1] - y_range[0]) / resolution))
        return cls((x_range[0], y_range[0]), resolution, np.zeros((nx, ny), dtype=bool))

    def add_box(self, center: tuple[float, float], size: tuple[float, float], yaw: float = 0.0) -> None:
        """Mark cells whose centre lies in a rotated rectangle (size = full lengths)."""
        xs = self.origin[0] + (np.arange(self.occupied.shape[0]) + 0.5) * self.resolution
        ys = self.origin[1] + (np.arange(self.occupied.shape[1]) + 0.5) * self.resolution
        gx, gy = np.meshgrid(xs - center[0], ys - center[1], indexing="ij")
        c, s = np.cos(yaw), np.sin(yaw)
        u, v = c * gx + s * gy, -s * gx + c * gy
        self.occupied |= (np.abs(u) <= size[0] / 2) & (np.abs(v) <= size[1] / 2)

    def hits(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) world points -> (...,) occupied (points off the grid count as free)."""
        idx = np.floor((points - np.asarray(self.origin)) / self.resolution).astype(np.int64)
        inside = (idx >= 0).all(-1) & (idx[..., 0] < self.occupied.shape[0]) & (idx[..., 1] < self.occupied.shape[1])
        out = np.zeros(points.shape[:-1], dtype=bool)
        out[inside] = self.occupied[idx[inside][:, 0], idx[inside][:, 1]]
        return out


@dataclass
class PlannerConfig:
    """The planner's settings; the robot's feet and lattice come from its spec (``PlannerConfig.for_robot``).

    Attributes:
        lattice: The swing-foot placements.
        foot_size: (length, width) of a sole (m).
        stance_half_width: |y| of each sole centre standing (m): the feet at the start and the goal.
    """

    lattice: Lattice
    foot_size: tuple[float, float]
    stance_half_width: float
    margin: float = 0.03  # m, clearance between a foot and an occupied cell
    turn_cost: float = 0.5
    distance_cost: float = 0.5
    epsilons: tuple[float, ...] = (3.0, 2.0, 1.5, 1.0)
    max_expansions: int = 3000  # over all passes (the first solution may need ~2,500 behind obstacles)
    refine_expansions: int = 150  # per refinement pass after the first solution
    goal_position_tolerance: float = 0.15  # m, stance foot near its goal foot before the final alignment
    goal_yaw_tolerance: float = 0.25  # rad

    @classmethod
    def for_robot(cls, robot: RobotSpec, **overrides: object) -> PlannerConfig:
        """The settings for ``robot``'s feet and steps, with ``overrides`` of the other fields."""
        sized = dict(
            lattice=Lattice.for_robot(robot), foot_size=robot.foot_size, stance_half_width=robot.stance_half_width
        )
        return cls(**{**sized, **overrides})  # type: ignore[arg-type]


@dataclass
class PlanResult:
    """``steps`` (K, 4) as (x, y, z, yaw), or None when no plan was found; ``expansions`` over all passes."""

    steps: np.ndarray | None
    expansions: int
    cost: float = float("inf")

    @property
    def found(self) -> bool:
        return self.steps is not None


def _foot_points(x, y, yaw, margin: float, foot_size: tuple[float, float]) -> np.ndarray:
    """(n, P, 2) sample points covering (length, width) foot rectangles (inflated by margin) at poses of shape (n,)."""
    hl, hw = foot_size[0] / 2 + margin, foot_size[1] / 2 + margin
    u, v = np.meshgrid(np.linspace(-hl, hl, 7), np.linspace(-hw, hw, 4), indexing="ij")
    u, v = u.ravel(), v.ravel()
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    return np.stack([x[:, None] + c * u - s * v, y[:, None] + s * u + c * v], axis=-1)


def _overlap(a: np.ndarray, b: np.ndarray, margin: float, foot_size: tuple[float, float]) -> np.ndarray:
    """Separating-axis test of (length, width) foot rectangles at poses a, b of shape (n, 3) -> (n,) overlapping."""
    half = np.array([foot_size[0] / 2 + margin / 2, foot_size[1] / 2 + margin / 2])
    axes, corners = [], []
    for pose in (a, b):
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        ex, ey = np.stack([c, s], -1), np.stack([-s, c], -1)
        axes += [ex, ey]
        signs = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float) * half
        corners.append(pose[:, None, :2] + signs[None, :, :1] * ex[:, None] + signs[None, :, 1:] * ey[:, None])
    separated = np.zeros(len(a), dtype=bool)
    for axis in axes:
        pa = np.einsum("nkd,nd->nk", corners[0], axis)
        pb = np.einsum("nkd,nd->nk", corners[1], axis)
        separated |= (pa.max(1) < pb.min(1)) | (pb.max(1) < pa.min(1))
    return ~separated


def relative_step(stance: np.ndarray, swing: np.ndarray, stance_side: float) -> np.ndarray:
    """(forward, separation, turn) of a swing-foot pose (x, y, yaw) relative to the stance foot (..., 3)."""
    dx, dy = swing[..., 0] - stance[..., 0], swing[..., 1] - stance[..., 1]
    c, s = np.cos(stance[..., 2]), np.sin(stance[..., 2])
    turn = (swing[..., 2] - stance[..., 2] + np.pi) % (2 * np.pi) - np.pi
    return np.stack([c * dx + s * dy, -stance_side * (-s * dx + c * dy), turn], axis=-1)


def step_is_feasible(stance, swing, stance_side: float, cfg: PlannerConfig, grid: Grid) -> bool:
    """A swing-foot placement within the lattice's continuous bounds, collision-free, not on the stance foot."""
    lattice, margin = cfg.lattice, cfg.margin
    fwd, sep, turn = relative_step(np.asarray(stance), np.asarray(swing), stance_side)
    ok = lattice.forward_range[0] - 1e-9 <= fwd <= lattice.forward_range[1] + 1e-9
    ok &= lattice.separation_range[0] - 1e-9 <= sep <= lattice.separation_range[1] + 1e-9
    ok &= abs(turn) <= lattice.max_turn + 1e-9
    swing = np.asarray(swing, dtype=float)[None]
    ok &= not grid.hits(_foot_points(swing[:, 0], swing[:, 1], swing[:, 2], margin, cfg.foot_size)).any()
    ok &= not _overlap(np.asarray(stance, dtype=float)[None], swing, 0.0, cfg.foot_size)[0]
    return bool(ok)


def goal_feet(goal: np.ndarray, stance_half_width: float) -> dict[float, np.ndarray]:
    """Side -> (x, y, yaw) of each foot standing at the goal pose (x, y, yaw), ``stance_half_width`` (m) from it."""
    gx, gy, gyaw = goal
    c, s = np.cos(gyaw), np.sin(gyaw)
    return {
        side: np.array([gx - s * side * stance_half_width, gy + c * side * stance_half_width, gyaw])
        for side in (-1.0, 1.0)
    }


def plan(start: np.ndarray, goal: np.ndarray, grid: Grid, cfg: PlannerConfig) -> PlanResult:
    """Plan footsteps from the robot standing at ``start`` (x, y, yaw) to standing at ``goal``.

    Returns:
        ``PlanResult`` with steps (K, 4): the two standing feet (the first to move, then the other), the
        planned steps, and the final pair side by side at the goal; ``steps`` is None if no plan exists within
        the budget (an unreachable goal is not an error).
    """
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    feet0, feet_goal = goal_feet(start, cfg.stance_half_width), goal_feet(goal, cfg.stance_half_width)
    for side in (-1.0, 1.0):
        for pose in (feet0[side], feet_goal[side]):
            if grid.hits(_foot_points(pose[None, 0], pose[None, 1], pose[None, 2], cfg.margin, cfg.foot_size)).any():
                return PlanResult(None, 0)
    actions = cfg.lattice.actions()
    fields = {"grid": grid, **{side: distance_field(grid, feet_goal[side][:2]) for side in (-1.0, 1.0)}}
    best: PlanResult = PlanResult(None, 0)
    expansions = 0
    for epsilon in cfg.epsilons:
        budget = cfg.max_expansions - expansions
        if best.found:
            budget = min(budget, cfg.refine_expansions)
        if budget <= 0:
            break
        result = _weighted_astar(feet0, feet_goal, grid, cfg, actions, epsilon, budget, best.cost, fields)
        expansions += result.expansions
        if result.found and result.cost < best.cost:
            best = result
    return PlanResult(best.steps, expansions, best.cost)


def distance_field(grid: Grid, goal_xy: np.ndarray) -> np.ndarray:
    """(nx, ny) shortest 8-connected path length (m) from each free cell centre to the goal's cell."""
    nx, ny = grid.occupied.shape
    field = np.full((nx, ny), np.inf)
    gi = np.clip(np.floor((goal_xy - np.asarray(grid.origin)) / grid.resolution).astype(int), 0, [nx - 1, ny - 1])
    field[gi[0], gi[1]] = 0.0
    heap = [(0.0, int(gi[0]), int(gi[1]))]
    moves = [(di, dj, grid.resolution * np.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj]
    occupied = grid.occupied
    while heap:
        d, i, j = heapq.heappop(heap)
        if d > field[i, j]:
            continue
        for di, dj, step in moves:
            a, b = i + di, j + dj
            if 0 <= a < nx and 0 <= b < ny and not occupied[a, b] and d + step < field[a, b]:
                field[a, b] = d + step
                heapq.heappush(heap, (d + step, a, b))
    return field


def _heuristic(poses: np.ndarray, side: float, feet_goal: dict, cfg: PlannerConfig, fields: dict) -> np.ndarray:
    """Lower bound on the steps left for stance feet of one side at poses (n, 3) -> (n,)."""
    target = feet_goal[side]
    grid, field = fields["grid"], fields[side]
    idx = np.floor((poses[:, :2] - np.asarray(grid.origin)) / grid.resolution).astype(np.int64)
    inside = (idx >= 0).all(1) & (idx[:, 0] < field.shape[0]) & (idx[:, 1] < field.shape[1])
    path = np.hypot(*(target[:2] - poses[:, :2]).T)  # off the grid: straight line
    path[inside] = field[idx[inside, 0], idx[inside, 1]] / 1.09  # inf inside obstacles
    distance = np.maximum(path - cfg.goal_position_tolerance - grid.resolution, 0.0)
    turn = np.maximum(np.abs((target[2] - poses[:, 2] + np.pi) % (2 * np.pi) - np.pi) - cfg.goal_yaw_tolerance, 0.0)
    return np.maximum(distance / cfg.lattice.max_reach, turn / cfg.lattice.max_turn)


def _weighted_astar(feet0, feet_goal, grid, cfg, actions, epsilon, budget, bound, fields) -> PlanResult:
    counter = itertools.count()
    open_list: list = []
    parents: dict = {}
    g_cost: dict = {}
    for side in (-1.0, 1.0):  # either foot may stand while the other makes the first step
        key = _keys(side, feet0[side][None])[0]
        g_cost[key] = 0.0
        parents[key] = (None, side, feet0[side])
        h = _heuristic(feet0[side][None], side, feet_goal, cfg, fields)[0]
        heapq.heappush(open_list, (epsilon * h, next(counter), key))
    closed: set = set()
    expansions = 0
    step_cost = 1.0 + cfg.turn_cost * np.abs(actions[:, 2]) + cfg.distance_cost * np.hypot(actions[:, 0], actions[:, 1])
    while open_list and expansions < budget:
        _, _, key = heapq.heappop(open_list)
        if key in closed:
            continue
        closed.add(key)
        expansions += 1
        _, side, pose = parents[key]
        g = g_cost[key]
        finish = _finish(pose, side, feet_goal, grid, cfg)
        if finish is not None:
            cost = g + sum(_step_cost(a, b, cfg) for a, b in zip([pose, *finish[:-1]], finish, strict=True))
            if cost < bound:
                return PlanResult(_trace(parents, key, feet0, finish), expansions, cost)
        # successors: the swing foot (-side) lands at each lattice action around the stance foot
        c, s = np.cos(pose[2]), np.sin(pose[2])
        lateral = -side * actions[:, 1]
        new = np.stack(
            [
                pose[0] + c * actions[:, 0] - s * lateral,
                pose[1] + s * actions[:, 0] + c * lateral,
                pose[2] + actions[:, 2],
            ],
            axis=1,
        )
        free = ~grid.hits(_foot_points(new[:, 0], new[:, 1], new[:, 2], cfg.margin, cfg.foot_size)).any(axis=1)
        free &= ~_overlap(np.repeat(pose[None], len(new), 0), new, 0.0, cfg.foot_size)
        idx = np.flatnonzero(free)
        if not len(idx):
            continue
        child_g = g + step_cost[idx]
        child_f = child_g + epsilon * _heuristic(new[idx], -side, feet_goal, cfg, fields)
        for ckey, i, cg, f in zip(
            _keys(-side, new[idx]), idx.tolist(), child_g.tolist(), child_f.tolist(), strict=True
        ):
            if ckey in closed or cg >= g_cost.get(ckey, np.inf) or f >= bound:
                continue
            g_cost[ckey] = cg
            parents[ckey] = (key, -side, new[i])
            heapq.heappush(open_list, (f, next(counter), ckey))
    return PlanResult(None, expansions)


_KEY_SCALE = np.array([0.05, 0.05, np.pi / 32])


def _keys(side: float, poses: np.ndarray) -> list[tuple]:
    """Discretized search keys of stance feet of one side at poses (n, 3)."""
    cells = np.round(poses / _KEY_SCALE).astype(np.int64).tolist()
    return [(side, *c) for c in cells]


def _step_cost(a: np.ndarray, b: np.ndarray, cfg: PlannerConfig) -> float:
    turn = abs((b[2] - a[2] + np.pi) % (2 * np.pi) - np.pi)
    return 1.0 + cfg.turn_cost * turn + cfg.distance_cost * float(np.hypot(b[0] - a[0], b[1] - a[1]))


def _finish(pose, side, feet_goal, grid, cfg) -> list[np.ndarray] | None:
    """The final alignment: swing foot to its goal pose, then the stance foot to its own (None if infeasible)."""
    own = feet_goal[side]
    if np.hypot(*(own[:2] - pose[:2])) > cfg.goal_position_tolerance:
        return None
    if abs((own[2] - pose[2] + np.pi) % (2 * np.pi) - np.pi) > cfg.goal_yaw_tolerance:
        return None
    other = feet_goal[-side]
    if not step_is_feasible(pose, other, side, cfg, grid):
        return None
    if np.allclose(pose, own, atol=1e-6):
        return [other]
    if not step_is_feasible(other, own, -side, cfg, grid):
        return None
    return [other, own]


def _trace(parents: dict, key, feet0: dict, finish: list[np.ndarray]) -> np.ndarray:
    chain = []
    while key is not None:
        parent, side, pose = parents[key]
        chain.append((side, pose))
        key = parent
    chain.reverse()
    first_stance = chain[0][0]
    poses = [feet0[-first_stance], feet0[first_stance]] + [p for _, p in chain[1:]] + list(finish)
    out = np.zeros((len(poses), 4))
    out[:, [0, 1, 3]] = np.array(poses)
    return out
