#!/usr/bin/env python3
"""Generate the benchmark and test scenes in configs/scenes/ and check them.

    python3 scripts/gen_scenes.py [--out DIR]

Writes corridor2d.xml, maze2d.xml, serpentine2d.xml, hole3d.xml (+ plate_with_hole.stl),
blocked2d.xml, narrow2d.xml, doorway_se2.xml (a bar that turns: space SE2) and peg_se3.xml (a peg
that passes a hole only upright: space SE3). Standard library only and deterministic: the same script always writes the same
bytes (the maze comes from a fixed-seed LCG, not from `random`).

Every scene is checked before its summary line is printed: init and goal must be collision free,
and a breadth-first search over a grid of robot reference-point positions (0.005 m in 2-D,
0.02 m in 3-D; x, y, heading for SE2) must find a path -- or, for blocked2d, must not. The check uses exact
robot/box distances, so "inflating the walls by the robot" is done precisely (rounded corners
included). Touching counts as collision. The script exits with status 1 if a check fails.

All obstacles are axis-aligned boxes (the 3-D plate is a mesh, but the same four cuboids that
make up the mesh are used for the check), and robots are a single box, cylinder (axis z) or
sphere at the reference point.
"""

import argparse
import math
import os
import sys
from collections import deque

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.join(os.path.dirname(HERE), "configs", "scenes")

WALL_Z = 0.2  # height of 2-D wall boxes, centred at the robot's height z = 0


# --------------------------------------------------------------------------------------------
# Geometry


class Box:
    """Axis-aligned box obstacle given by its lower and upper corners (world frame)."""

    def __init__(self, lo, hi):
        assert all(h > l for l, h in zip(lo, hi)), (lo, hi)
        self.lo = tuple(lo)
        self.hi = tuple(hi)

    @staticmethod
    def from_xy(x0, x1, y0, y1, z=0.0, height=WALL_Z):
        """A 2-D wall: x and y extents, tall enough along z to stop the robot."""
        return Box((x0, y0, z - height / 2), (x1, y1, z + height / 2))

    @property
    def centre(self):
        return tuple((l + h) / 2 for l, h in zip(self.lo, self.hi))

    @property
    def size(self):
        return tuple(h - l for l, h in zip(self.lo, self.hi))


class Robot:
    """kind is 'box' (size), 'cylinder' (radius, length; axis z) or 'sphere' (radius)."""

    def __init__(self, kind, size=None, radius=None, length=None):
        self.kind, self.size, self.radius, self.length = kind, size, radius, length

    def half_extent(self):
        """Half extent of the robot's bounding box along x, y, z."""
        if self.kind == "box":
            return tuple(s / 2 for s in self.size)
        if self.kind == "cylinder":
            return (self.radius, self.radius, self.length / 2)
        return (self.radius,) * 3

    def distance(self, q, box):
        """Exact distance between the robot placed at q (x, y, z) and an axis-aligned box."""
        if self.kind == "box":
            gaps = [max(0.0, abs(c - b) - (r + h))
                    for c, b, r, h in zip(q, box.centre, self.half_extent(), (s / 2 for s in box.size))]
            return math.sqrt(sum(g * g for g in gaps))
        # Vector from q to the nearest point of the box, per axis.
        d = [max(l - c, 0.0, c - h) for c, l, h in zip(q, box.lo, box.hi)]
        if self.kind == "sphere":
            return max(0.0, math.sqrt(sum(v * v for v in d)) - self.radius)
        # Cylinder = disc x segment, box = rectangle x segment: the distances combine orthogonally.
        dxy = max(0.0, math.hypot(d[0], d[1]) - self.radius)
        dz = max(0.0, abs(q[2] - box.centre[2]) - (self.length / 2 + box.size[2] / 2))
        return math.hypot(dxy, dz)

    def xml(self):
        if self.kind == "box":
            return '<box size="%s"/>' % nums(self.size)
        if self.kind == "cylinder":
            return '<cylinder radius="%s" length="%s"/>' % (num(self.radius), num(self.length))
        return '<sphere radius="%s"/>' % num(self.radius)


def clearance(robot, q, boxes):
    return min((robot.distance(q, b) for b in boxes), default=math.inf)


# --------------------------------------------------------------------------------------------
# XML output


def num(v):
    """Shortest stable decimal for v (6 decimals at most, no '-0')."""
    s = ("%.6f" % v).rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def nums(vs):
    return " ".join(num(v) for v in vs)


class Scene:
    def __init__(self, name, dim, comment, lo, hi, robot, init, goal, planner, z=0.0, robot_name="robot"):
        self.name, self.dim, self.comment, self.robot_name = name, dim, comment, robot_name
        self.lo, self.hi, self.z = lo, hi, z
        self.robot, self.init, self.goal, self.planner = robot, init, goal, planner
        self.bodies = []       # (name, xml lines of the <obstacle> element)
        self.check_boxes = []  # world-frame boxes used by the checks
        self.extra_files = {}  # file name -> bytes written next to the scene
        self.space = None      # "SE2": x, y and the heading; "SE3": x, y, z and roll pitch yaw
        self.rpy = None        # SE3: (init's, goal's) roll pitch yaw, written after x y z

    def add_box(self, name, box):
        """One <obstacle> made of one box, placed by the shape's xyz."""
        self.bodies.append(['<obstacle name="%s">' % name,
                            '  <box size="%s" xyz="%s"/>' % (nums(box.size), nums(box.centre)),
                            '</obstacle>'])
        self.check_boxes.append(box)

    def add_mesh(self, name, file, data, xyz, pieces):
        """One <obstacle> made of a mesh; pieces are its world-frame cuboids for the checks."""
        self.bodies.append(['<obstacle name="%s" xyz="%s">' % (name, nums(xyz)),
                            '  <mesh file="%s" scale="1"/>' % file,
                            '</obstacle>'])
        self.check_boxes.extend(pieces)
        self.extra_files[file] = data

    def q3(self, q):
        return tuple(q) + (self.z,) if self.dim == 2 else tuple(q)

    def xml(self):
        assert "--" not in self.comment
        out = ["<!--"]
        out += ["  " + line if line else "" for line in self.comment.strip("\n").split("\n")]
        out += ["  Generated by scripts/gen_scenes.py; edit the generator, not this file.", "-->"]
        if self.space:
            out.append('<scene name="%s" space="%s">' % (self.name, self.space))
        else:
            out.append('<scene name="%s" dim="%d">' % (self.name, self.dim))
        bounds = '  <bounds min="%s" max="%s"' % (nums(self.lo), nums(self.hi))
        out.append(bounds + (' z="%s"/>' % num(self.z) if self.dim == 2 else "/>"))
        out.append('  <robot name="%s">' % self.robot_name)
        out.append("    " + self.robot.xml())
        out.append("  </robot>")
        for lines in self.bodies:
            out += ["  " + line for line in lines]
        init, goal = tuple(self.init), tuple(self.goal)
        if self.rpy:
            init, goal = init + tuple(self.rpy[0]), goal + tuple(self.rpy[1])
        out.append('  <query init="%s" goal="%s"/>' % (nums(init), nums(goal)))
        attrs = " ".join('%s="%s"' % (k, v) for k, v in self.planner.items())
        out.append("  <planner %s/>" % attrs)
        out.append("</scene>")
        return "\n".join(out) + "\n"


# --------------------------------------------------------------------------------------------
# Grid search over reference-point positions


class Grid:
    """Free/occupied grid of robot reference points from lo to hi (inclusive) at step h."""

    def __init__(self, scene, h, boxes=None):
        self.scene, self.h = scene, h
        self.n = [int(round((b - a) / h)) + 1 for a, b in zip(scene.lo, scene.hi)]
        assert all(abs(scene.lo[a] + (self.n[a] - 1) * h - scene.hi[a]) < 1e-9 for a in range(scene.dim))
        total = 1
        for k in self.n:
            total *= k
        self.blocked = bytearray(total)
        robot = scene.robot
        ext = robot.half_extent()
        for box in (scene.check_boxes if boxes is None else boxes):
            # Only points within the box grown by the robot's half extent can collide.
            ranges = []
            for a in range(scene.dim):
                i0 = max(0, int(math.floor((box.lo[a] - ext[a] - scene.lo[a]) / h)))
                i1 = min(self.n[a] - 1, int(math.ceil((box.hi[a] + ext[a] - scene.lo[a]) / h)))
                ranges.append(range(i0, i1 + 1))
            for idx in _product(ranges):
                flat = self.flat(idx)
                if not self.blocked[flat] and robot.distance(self.point(idx), box) <= 1e-9:
                    self.blocked[flat] = 1

    def flat(self, idx):
        f = 0
        for a in range(self.scene.dim):
            f = f * self.n[a] + idx[a]
        return f

    def unflat(self, f):
        idx = []
        for a in reversed(range(self.scene.dim)):
            idx.append(f % self.n[a])
            f //= self.n[a]
        return tuple(reversed(idx))

    def point(self, idx):
        return self.scene.q3([self.scene.lo[a] + idx[a] * self.h for a in range(self.scene.dim)])

    def nearest(self, q):
        return tuple(int(round((q[a] - self.scene.lo[a]) / self.h)) for a in range(self.scene.dim))

    def free_cells(self):
        return len(self.blocked) - sum(self.blocked)

    def bfs(self, start, goal):
        """4-connected (6 in 3-D) BFS. Returns (path as points, cells reached)."""
        s, g = self.flat(self.nearest(start)), self.flat(self.nearest(goal))
        if self.blocked[s] or self.blocked[g]:
            raise CheckFailed("init or goal grid point is blocked")
        parent = {s: -1}
        todo = deque([s])
        dim = self.scene.dim
        while todo:
            f = todo.popleft()
            if f == g:
                break
            idx = self.unflat(f)
            for a in range(dim):
                for step in (-1, 1):
                    j = idx[a] + step
                    if 0 <= j < self.n[a]:
                        nb = list(idx)
                        nb[a] = j
                        fn = self.flat(nb)
                        if fn not in parent and not self.blocked[fn]:
                            parent[fn] = f
                            todo.append(fn)
        if g not in parent:
            return None, len(parent)
        path = []
        f = g
        while f != -1:
            path.append(self.point(self.unflat(f)))
            f = parent[f]
        return path[::-1], len(parent)


def _product(ranges):
    if not ranges:
        yield ()
        return
    for i in ranges[0]:
        for rest in _product(ranges[1:]):
            yield (i,) + rest


def path_length(path):
    return sum(math.dist(p, q) for p, q in zip(path, path[1:]))


def bends(path):
    """Direction changes between straight runs of 4+ grid steps (short staircase jogs ignored)."""
    dirs = [tuple(round((b - a) * 1e6) for a, b in zip(p, q)) for p, q in zip(path, path[1:])]
    runs = []
    for d in dirs:
        if runs and runs[-1][0] == d:
            runs[-1][1] += 1
        else:
            runs.append([d, 1])
    long_runs = [d for d, k in runs if k >= 4]
    return sum(1 for a, b in zip(long_runs, long_runs[1:]) if a != b)


class CheckFailed(Exception):
    pass


def require(cond, what):
    if not cond:
        raise CheckFailed(what)


def check_query(scene, min_clearance=0.0):
    ci = clearance(scene.robot, scene.q3(scene.init), scene.check_boxes)
    cg = clearance(scene.robot, scene.q3(scene.goal), scene.check_boxes)
    require(ci > min_clearance, "init clearance %.4f <= %.4f" % (ci, min_clearance))
    require(cg > min_clearance, "goal clearance %.4f <= %.4f" % (cg, min_clearance))
    return ci, cg


# --------------------------------------------------------------------------------------------
# 1. corridor2d and 5. blocked2d

CORRIDOR_CUBE = 0.06
CORRIDOR_FREE = 0.03                       # C-free width of the corridor
CORRIDOR_WIDTH = CORRIDOR_CUBE + CORRIDOR_FREE  # 0.09 between the blocks
# Corridor centre x. Not 0.5: at 0.51 the C-free interval [0.495, 0.525] contains a whole
# depth-6 cell [0.5, 0.515625] and three depth-7 cells, so the corridor is resolvable at both
# depths and blocked2d fails for the plug, not for lack of resolution.
CORRIDOR_X = 0.51
BAND = (0.35, 0.65)                        # y extent of the blocks = length of the corridor


def corridor_common(name, comment, depth):
    s = Scene(name, 2, comment, (0, 0), (1, 1), Robot("box", size=(CORRIDOR_CUBE,) * 3),
              (0.9, 0.9), (0.1, 0.1), {"max-depth": depth}, robot_name="cube")
    x0, x1 = CORRIDOR_X - CORRIDOR_WIDTH / 2, CORRIDOR_X + CORRIDOR_WIDTH / 2
    # The blocks touch the bounds, so the C-obstacles cover the whole band outside the corridor.
    s.add_box("left-block", Box.from_xy(0.0, x0, BAND[0], BAND[1]))
    s.add_box("right-block", Box.from_xy(x1, 1.0, BAND[0], BAND[1]))
    return s


def corridor2d():
    s = corridor_common("corridor2d", """
corridor2d: Fig. 5 of Vazquez et al., IROS 2010. A cube robot (0.06 m) must pass through a
single straight corridor between two large blocks that fill the band y in [0.35, 0.65] and
touch the bounds, so the corridor is the only way from init (top right) to goal (bottom left).
Corridor: x in [0.465, 0.555] (0.09 m wide), so the C-free corridor for the cube's centre is
x in [0.495, 0.525], 0.03 m wide and 0.36 m long.
""", 7)
    return s, verify_corridor


def verify_corridor(s):
    ci, cg = check_query(s, 0.03)
    grid = Grid(s, 0.005)
    path, _ = grid.bfs(s.init, s.goal)
    require(path is not None, "no BFS path")
    # Every crossing of the band's middle line lies in the C-free corridor.
    crossings = [p[0] for p in path if abs(p[1] - 0.5) < 1e-9]
    lo, hi = CORRIDOR_X - CORRIDOR_FREE / 2, CORRIDOR_X + CORRIDOR_FREE / 2
    require(crossings and all(lo - 1e-9 <= x <= hi + 1e-9 for x in crossings), "path avoids the corridor")
    mid = grid.nearest((0.0, 0.5))[1]
    free_at_mid = [i for i in range(grid.n[0]) if not grid.blocked[grid.flat((i, mid))]]
    # With the corridor plugged there must be no path (the blocks leave no way around).
    plugged = Grid(s, 0.005, s.check_boxes + [plug_box()])
    p2, _ = plugged.bfs(s.init, s.goal)
    require(p2 is None, "a path exists with the corridor plugged")
    return ("corridor C-free width %.3f m (%d grid points at y=0.5), clearance init %.3f goal %.3f; "
            "BFS path %d steps, %.3f m; plugged: no path" %
            (CORRIDOR_FREE, len(free_at_mid), ci, cg, len(path) - 1, path_length(path)))


def plug_box():
    x0, x1 = CORRIDOR_X - CORRIDOR_WIDTH / 2, CORRIDOR_X + CORRIDOR_WIDTH / 2
    return Box.from_xy(x0 - 0.01, x1 + 0.01, 0.49, 0.51)  # overlaps both blocks by 0.01


def blocked2d():
    s = corridor_common("blocked2d", """
blocked2d: corridor2d with the corridor closed. Same cube robot, blocks, init and goal, plus a
0.02 m plug across the corridor at y = 0.5 overlapping both blocks: there is NO free path
from init to goal (tests the no-channel case).
""", 6)
    s.add_box("plug", plug_box())
    return s, verify_blocked


def verify_blocked(s):
    ci, cg = check_query(s, 0.03)
    grid = Grid(s, 0.005)
    path, reached = grid.bfs(s.init, s.goal)
    require(path is None, "a path exists although the corridor is plugged")
    return ("clearance init %.3f goal %.3f; BFS: no path (%d of %d free grid points reachable from init)"
            % (ci, cg, reached, grid.free_cells()))


# --------------------------------------------------------------------------------------------
# 2. maze2d

MAZE_N = 10          # cells per side
MAZE_PITCH = 0.1     # cell pitch = corridor 0.08 + wall 0.02
MAZE_WALL = 0.02
MAZE_ROOM = {(4, 4), (5, 4), (4, 5), (5, 5)}  # open 2x2 room around the centre (0.5, 0.5)
MAZE_GOAL_CELL = (9, 0)
MAZE_SEED = 19  # of seeds 1..29, a way of 28 cells: long enough to need guidance, not a tour


class Lcg:
    """64-bit LCG (Knuth's MMIX constants): the same numbers on every Python version."""

    def __init__(self, seed):
        self.state = seed

    def below(self, n):
        self.state = (self.state * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        return (self.state >> 33) % n


def carve_maze(seed):
    """Recursive-backtracker spanning tree over the cells, the room counting as one node.

    Returns the set of open passages, each a frozenset of two adjacent cells.
    """
    rng = Lcg(seed)
    opened = set()
    room = sorted(MAZE_ROOM)
    for a in room:
        for b in room:
            if abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1:
                opened.add(frozenset((a, b)))
    visited = set(room)
    stack = list(room)
    while stack:
        i, j = stack[-1]
        nbs = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))]
        nbs = [c for c in nbs if 0 <= c[0] < MAZE_N and 0 <= c[1] < MAZE_N and c not in visited]
        if not nbs:
            stack.pop()
            continue
        c = nbs[rng.below(len(nbs))]
        opened.add(frozenset(((i, j), c)))
        visited.add(c)
        stack.append(c)
    return opened


def maze_walls(opened):
    """Closed interior wall segments merged into straight runs, as boxes."""
    half = MAZE_WALL / 2
    boxes = []
    for k in range(1, MAZE_N):
        line = k * MAZE_PITCH
        # Vertical line x = line: segment j separates (k-1, j) and (k, j).
        # Horizontal line y = line: segment i separates (i, k-1) and (i, k).
        for vertical in (True, False):
            closed = [frozenset((((k - 1, m), (k, m)) if vertical else ((m, k - 1), (m, k))))
                      not in opened for m in range(MAZE_N)]
            m = 0
            while m < MAZE_N:
                if not closed[m]:
                    m += 1
                    continue
                m0 = m
                while m < MAZE_N and closed[m]:
                    m += 1
                a, b = m0 * MAZE_PITCH - half, m * MAZE_PITCH + half
                boxes.append(Box.from_xy(line - half, line + half, a, b) if vertical
                             else Box.from_xy(a, b, line - half, line + half))
    return boxes


def maze_ascii(opened, start, goal):
    """Plan view, north up: '#' wall, S start room, G goal cell."""
    n = 2 * MAZE_N + 1
    g = [["#"] * n for _ in range(n)]
    for i in range(MAZE_N):
        for j in range(MAZE_N):
            g[2 * j + 1][2 * i + 1] = " "
    for p in opened:
        (i0, j0), (i1, j1) = sorted(p)
        g[j0 + j1 + 1][i0 + i1 + 1] = " "
    g[MAZE_N][MAZE_N] = " "  # no post in the middle of the centre room
    g[2 * start[1] + 1][2 * start[0] + 1] = "S"
    g[2 * goal[1] + 1][2 * goal[0] + 1] = "G"
    return "\n".join("".join(c * 2 for c in row) for row in reversed(g))


def maze_stats(opened):
    """(cells on the room-to-goal path, dead ends) of the maze graph."""
    adj = {}
    for p in opened:
        a, b = tuple(p)
        adj.setdefault(a, []).append(b)
        adj.setdefault(b, []).append(a)
    start = (4, 4)
    parent = {start: None}
    todo = deque([start])
    while todo:
        c = todo.popleft()
        for d in adj[c]:
            if d not in parent:
                parent[d] = c
                todo.append(d)
    n, c = 0, MAZE_GOAL_CELL
    while c is not None:
        n, c = n + 1, parent[c]
    dead = sum(1 for c, ds in adj.items() if len(ds) == 1 and c not in MAZE_ROOM and c != MAZE_GOAL_CELL)
    return n, dead


def maze2d():
    opened = carve_maze(MAZE_SEED)
    path_cells, dead_ends = maze_stats(opened)
    gi, gj = MAZE_GOAL_CELL
    goal = ((gi + 0.5) * MAZE_PITCH, (gj + 0.5) * MAZE_PITCH)
    art = maze_ascii(opened, (4, 5), MAZE_GOAL_CELL)
    s = Scene("maze2d", 2, """
maze2d: Fig. 6 of "Haptic Guidance using Primitives for the Execution of Virtual Robotic
Tasks". A cylinder robot (radius 0.02, length 0.05) goes from the open 2x2 room at the maze
centre (0.5, 0.5) to the bottom-right cell (0.95, 0.05).
A perfect maze on a 10 x 10 grid of 0.1 m cells (seed %d): 0.02 m walls on the grid lines,
corridors 0.08 m wide, so 0.04 m of C-free width for the robot's centre. Outer walls are
centred on the bounds. The way to the goal crosses %d cells; the maze has %d dead ends.
Plan view (north up, S start room, G goal):

%s
""" % (MAZE_SEED, path_cells, dead_ends, art),
        (0, 0), (1, 1), Robot("cylinder", radius=0.02, length=0.05), (0.5, 0.5), goal,
        {"max-depth": 7}, robot_name="puck")
    h = MAZE_WALL / 2
    outer = [Box.from_xy(-h, 1 + h, -h, h), Box.from_xy(-h, 1 + h, 1 - h, 1 + h),
             Box.from_xy(-h, h, -h, 1 + h), Box.from_xy(1 - h, 1 + h, -h, 1 + h)]
    for name, box in zip(("outer-south", "outer-north", "outer-west", "outer-east"), outer):
        s.add_box(name, box)
    for k, box in enumerate(maze_walls(opened)):
        s.add_box("wall-%02d" % k, box)
    s.maze_info = (path_cells, dead_ends)
    return s, verify_maze


def verify_maze(s):
    ci, cg = check_query(s)
    grid = Grid(s, 0.005)
    path, _ = grid.bfs(s.init, s.goal)
    require(path is not None, "no BFS path")
    nb = bends(path)
    require(nb >= 3, "only %d bends" % nb)
    require(s.maze_info[1] >= 3, "only %d dead ends" % s.maze_info[1])
    return ("%d walls, corridor 0.08 m (C-free 0.04 m), clearance init %.3f goal %.3f; "
            "maze path %d cells, %d dead ends; BFS path %d steps, %.3f m, %d bends" %
            (len(s.check_boxes), ci, cg, s.maze_info[0], s.maze_info[1], len(path) - 1,
             path_length(path), nb))


# --------------------------------------------------------------------------------------------
# 3. serpentine2d

SERP_WALLS = 19
SERP_T = 0.01        # wall thickness
SERP_PITCH = 0.05    # lane 0.04 + wall 0.01
SERP_R = 0.008


def serpentine2d():
    s = Scene("serpentine2d", 2, """
serpentine2d: long boustrophedon maze for benchmarks. 19 parallel walls (0.01 m thick) at
y = 0.05, 0.10, ..., 0.95 and outer walls centred on the bounds make 20 lanes 0.04 m wide;
the gaps (0.04 m) alternate between the right end (odd walls, counting from the bottom) and
the left end. A cylinder robot (radius 0.008, length 0.05, C-free lane width 0.024 m) goes
from the left end of the bottom lane to the left end of the top lane through every lane.
""", (0, 0), (1, 1), Robot("cylinder", radius=SERP_R, length=0.05), (0.05, 0.025), (0.05, 0.975),
        {"max-depth": 8}, robot_name="puck")
    h = SERP_T / 2
    s.add_box("outer-south", Box.from_xy(-h, 1 + h, -h, h))
    s.add_box("outer-north", Box.from_xy(-h, 1 + h, 1 - h, 1 + h))
    s.add_box("outer-west", Box.from_xy(-h, h, -h, 1 + h))
    s.add_box("outer-east", Box.from_xy(1 - h, 1 + h, -h, 1 + h))
    gap = SERP_PITCH - SERP_T
    for k in range(1, SERP_WALLS + 1):
        y = k * SERP_PITCH
        if k % 2:  # gap at the right end
            box = Box.from_xy(0.0, 1 - h - gap, y - h, y + h)
        else:      # gap at the left end
            box = Box.from_xy(h + gap, 1.0, y - h, y + h)
        s.add_box("wall-%02d" % k, box)
    return s, verify_serpentine


def verify_serpentine(s):
    ci, cg = check_query(s)
    grid = Grid(s, 0.005)
    path, _ = grid.bfs(s.init, s.goal)
    require(path is not None, "no BFS path")
    return ("20 lanes 0.04 m (C-free 0.024 m), gaps 0.04 m, clearance init %.3f goal %.3f; "
            "BFS path %d steps, %.3f m" % (ci, cg, len(path) - 1, path_length(path)))


# --------------------------------------------------------------------------------------------
# 4. hole3d

PLATE_Z, PLATE_T, HOLE = 0.5, 0.04, 0.2
STL_NAME = "plate_with_hole.stl"


def plate_pieces():
    """The plate minus the hole as four cuboids, in the plate's own frame (centred at 0)."""
    a, b, t = 0.5, HOLE / 2, PLATE_T / 2
    return [Box((-a, -a, -t), (a, -b, t)),   # south strip, full width
            Box((-a, b, -t), (a, a, t)),     # north strip, full width
            Box((-a, -b, -t), (-b, b, t)),   # west of the hole
            Box((b, -b, -t), (a, b, t))]     # east of the hole


def cuboid_triangles(box):
    """12 triangles, counter-clockwise seen from outside (normals point out)."""
    (x0, y0, z0), (x1, y1, z1) = box.lo, box.hi
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    quads = [((0, 3, 2, 1), (0, 0, -1)), ((4, 5, 6, 7), (0, 0, 1)),
             ((0, 1, 5, 4), (0, -1, 0)), ((2, 3, 7, 6), (0, 1, 0)),
             ((0, 4, 7, 3), (-1, 0, 0)), ((1, 2, 6, 5), (1, 0, 0))]
    tris = []
    for (a, b, c, d), n in quads:
        for tri in ((a, b, c), (a, c, d)):
            p = [v[k] for k in tri]
            assert _dot(_cross(_sub(p[1], p[0]), _sub(p[2], p[0])), n) > 0
            tris.append((n, p))
    # Closed: every directed edge is matched by its reverse.
    edges = [(t[1][k], t[1][(k + 1) % 3]) for t in tris for k in range(3)]
    assert sorted(edges) == sorted((e[1], e[0]) for e in edges)
    return tris


def _sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def ascii_stl(tris, name):
    out = ["solid " + name]
    for n, p in tris:
        out.append("  facet normal %s" % nums(n))
        out.append("    outer loop")
        out += ["      vertex %s" % nums(v) for v in p]
        out.append("    endloop")
        out.append("  endfacet")
    out.append("endsolid " + name)
    return ("\n".join(out) + "\n").encode("ascii")


def hole3d():
    s = Scene("hole3d", 3, """
hole3d: a sphere robot (radius 0.05) must pass through a square hole in a plate to get from
below it to above it. The plate (mesh plate_with_hole.stl: ASCII STL in the plate's frame,
four closed cuboids, 48 triangles, outward normals) spans the whole box in x and y, is 0.04 m
thick and centred at z = 0.5; the hole is 0.2 x 0.2 centred at (0.5, 0.5), so the sphere's centre passes within [0.45, 0.55]^2. Above the plate a
0.3 x 0.2 x 0.1 box (x 0.56..0.86, y 0.3..0.5, z 0.65..0.75) overhangs the east part of the
hole. Init (0.2, 0.2, 0.15) below the plate, goal (0.8, 0.8, 0.85) above it.
""", (0, 0, 0), (1, 1, 1), Robot("sphere", radius=0.05), (0.2, 0.2, 0.15), (0.8, 0.8, 0.85),
        {"max-depth": 6}, robot_name="ball")
    pieces = plate_pieces()
    tris = [t for b in pieces for t in cuboid_triangles(b)]
    stl = ascii_stl(tris, "plate_with_hole")
    centre = (0.5, 0.5, PLATE_Z)
    world = [Box(_add(b.lo, centre), _add(b.hi, centre)) for b in pieces]
    s.add_mesh("plate", STL_NAME, stl, centre, world)
    s.add_box("shelf", Box((0.56, 0.3, 0.65), (0.86, 0.5, 0.75)))
    s.stl_triangles = len(tris)
    return s, verify_hole


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def verify_hole(s):
    ci, cg = check_query(s, 0.03)
    grid = Grid(s, 0.02)
    path, _ = grid.bfs(s.init, s.goal)
    require(path is not None, "no BFS path")
    # Where the path's centre is level with the plate, it is inside the hole.
    inside = [p for p in path if abs(p[2] - PLATE_Z) <= PLATE_T / 2 + 1e-9]
    lo, hi = 0.5 - HOLE / 2 + s.robot.radius, 0.5 + HOLE / 2 - s.robot.radius
    require(inside and all(lo - 1e-9 <= p[0] <= hi + 1e-9 and lo - 1e-9 <= p[1] <= hi + 1e-9
                           for p in inside), "path passes the plate outside the hole")
    # With the hole filled there is no path at all: every path goes through the hole.
    t = PLATE_T / 2
    filler = Box((0.5 - HOLE / 2, 0.5 - HOLE / 2, PLATE_Z - t), (0.5 + HOLE / 2, 0.5 + HOLE / 2, PLATE_Z + t))
    filled = Grid(s, 0.02, s.check_boxes + [filler])
    p2, reached = filled.bfs(s.init, s.goal)
    require(p2 is None, "a path exists with the hole filled")
    return ("%s %d triangles, hole C-free [%.2f, %.2f]^2, clearance init %.3f goal %.3f; BFS path %d "
            "steps, %.2f m, through the hole; hole filled: no path (%d points reachable)" %
            (STL_NAME, s.stl_triangles, lo, hi, ci, cg, len(path) - 1, path_length(path), reached))


# --------------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------------
# 6. narrow2d

NARROW_R = 0.02
NARROW_UP = 0.052      # the two vertical strips: 12 mm wider than the robot (C-free 0.012 m)
NARROW_ACROSS = 0.048  # the horizontal strip: 8 mm wider (C-free 0.008 m)
NARROW_BAND = (0.25, 0.75)


def narrow2d():
    s = Scene("narrow2d", 2, """
narrow2d: narrow passages. A cylinder robot (radius 0.02, length 0.05) goes from a room at the
bottom to a room at the top through the only way across the solid band y in [0.25, 0.75]: up a
strip 0.052 m wide at x in [0.2, 0.252], along a strip 0.048 m wide at y in [0.476, 0.524] and
up a strip 0.052 m wide at x in [0.748, 0.8]. The strips are 12 and 8 mm wider than the robot:
C-free widths of 0.012 and 0.008 m for its centre, two and one planner cells at max-depth 8.
""", (0, 0), (1, 1), Robot("cylinder", radius=NARROW_R, length=0.05), (0.5, 0.1), (0.5, 0.9),
        {"max-depth": 8}, robot_name="puck")
    y0, y1 = NARROW_BAND
    ya, yb = 0.5 - NARROW_ACROSS / 2, 0.5 + NARROW_ACROSS / 2
    xa, xb = 0.2, 0.2 + NARROW_UP
    xc, xd = 0.8 - NARROW_UP, 0.8
    s.add_box("west", Box.from_xy(0.0, xa, y0, y1))
    s.add_box("south-east", Box.from_xy(xb, 1.0, y0, ya))
    s.add_box("north-west", Box.from_xy(xa, xc, yb, y1))
    s.add_box("east", Box.from_xy(xd, 1.0, ya, y1))
    return s, verify_narrow


def verify_narrow(s):
    ci, cg = check_query(s, 0.05)
    grid = Grid(s, 0.002)
    path, _ = grid.bfs(s.init, s.goal)
    require(path is not None, "no BFS path")
    across = [p[1] for p in path if abs(p[0] - 0.5) < 1e-9 and NARROW_BAND[0] < p[1] < NARROW_BAND[1]]
    require(across and all(abs(y - 0.5) <= (NARROW_ACROSS / 2 - NARROW_R) + 1e-9 for y in across),
            "the way across misses the horizontal strip")
    return ("strips 0.052 / 0.048 / 0.052 m (C-free 0.012 / 0.008 m), clearance init %.3f goal %.3f; "
            "BFS path %d steps, %.3f m" % (ci, cg, len(path) - 1, path_length(path)))


# --------------------------------------------------------------------------------------------
# 7. doorway_se2: a bar that must turn to pass a doorway narrower than it is long

BAR = (0.3, 0.04, 0.04)             # length along the bar's x, width, height
DOOR = (0.44, 0.56)                 # y extent of the doorway: 0.12 m, less than the bar's length
WALL_X = (0.46, 0.54)               # the wall's x extent: 0.08 m thick
HEADING_STEPS = 72                  # 5 degrees a step for the check


def bar_hits(q, box, margin=0.0):
    """Whether the bar at (x, y, heading) meets the box (grown by margin) in the plane: the
    separating axis test of two rectangles; touching counts as meeting."""
    c, s_ = math.cos(q[2]), math.sin(q[2])
    a, b = BAR[0] / 2, BAR[1] / 2
    p, r = box.size[0] / 2 + margin, box.size[1] / 2 + margin
    d = (q[0] - box.centre[0], q[1] - box.centre[1])
    for n in ((1.0, 0.0), (0.0, 1.0), (c, s_), (-s_, c)):
        ra = a * abs(n[0] * c + n[1] * s_) + b * abs(-n[0] * s_ + n[1] * c)
        rb = p * abs(n[0]) + r * abs(n[1])
        if abs(n[0] * d[0] + n[1] * d[1]) > ra + rb + 1e-12:
            return False
    return True


def doorway_se2():
    s = Scene("doorway_se2", 2, """
doorway_se2: a bar (0.3 x 0.04 m) must cross a wall through a doorway 0.12 m wide, so it has to
turn: it starts and ends across the doorway's axis (heading pi/2, its length along y), passes only
within about 40 degrees of the wall's normal, and turns back beyond it. The wall (x 0.46..0.54)
reaches past the bounds, so the doorway (y 0.44..0.56) is the only way. Space SE2: init and goal
are x y heading (radians); the heading is periodic.
""", (0, 0), (1, 1), Robot("box", size=BAR), (0.25, 0.5, math.pi / 2), (0.75, 0.5, math.pi / 2),
              {"max-depth": 7}, robot_name="bar")
    s.space = "SE2"
    s.add_box("wall-south", Box.from_xy(WALL_X[0], WALL_X[1], -0.2, DOOR[0]))
    s.add_box("wall-north", Box.from_xy(WALL_X[0], WALL_X[1], DOOR[1], 1.2))
    return s, verify_doorway


def verify_doorway(s):
    h, n = 0.01, 101
    thetas = [-math.pi + 2 * math.pi * k / HEADING_STEPS for k in range(HEADING_STEPS)]
    reach = math.hypot(BAR[0] / 2, BAR[1] / 2)

    def blocked(i, j, k):
        q = (i * h, j * h, thetas[k])
        if abs(q[0] - 0.5) > (WALL_X[1] - WALL_X[0]) / 2 + reach:
            return False
        return any(bar_hits(q, b) for b in s.check_boxes)

    free = {}

    def is_free(st):
        if st not in free:
            free[st] = not blocked(*st)
        return free[st]

    def bfs(start, goal, turns):
        parent = {start: None}
        todo = deque([start])
        while todo:
            st = todo.popleft()
            if st == goal:
                break
            i, j, k = st
            steps = [(i + 1, j, k), (i - 1, j, k), (i, j + 1, k), (i, j - 1, k)]
            if turns:
                steps += [(i, j, (k + 1) % HEADING_STEPS), (i, j, (k - 1) % HEADING_STEPS)]
            for nb in steps:
                if 0 <= nb[0] < n and 0 <= nb[1] < n and nb not in parent and is_free(nb):
                    parent[nb] = st
                    todo.append(nb)
        if goal not in parent:
            return None
        path, st = [], goal
        while st is not None:
            path.append(st)
            st = parent[st]
        return path[::-1]

    k0 = HEADING_STEPS * 3 // 4  # heading pi/2
    require(abs(thetas[k0] - math.pi / 2) < 1e-12, "heading grid")
    for q in (s.init, s.goal):
        require(not any(bar_hits(q, b, 0.05) for b in s.check_boxes), "init or goal within 0.05 of a wall")
    start, goal = (25, 50, k0), (75, 50, k0)
    path = bfs(start, goal, True)
    require(path is not None, "no BFS path")
    require(bfs(start, goal, False) is None, "the bar passes without turning")
    crossing = [thetas[k] for i, j, k in path if i == 50]
    worst = max(min(abs(t), math.pi - abs(t)) for t in crossing)
    window = [k for k in range(HEADING_STEPS) if is_free((50, 50, k))]
    return ("doorway %.2f m for a %.2f m bar; at the doorway's centre %d of %d headings are free; BFS path "
            "%d steps, turning to within %.0f degrees of the wall's normal; without turning: no path" %
            (DOOR[1] - DOOR[0], BAR[0], len(window), HEADING_STEPS, len(path) - 1, math.degrees(worst)))


# --------------------------------------------------------------------------------------------
# 8. peg_se3: a peg through a hole that it passes only upright

PEG = (0.3, 0.06, 0.06)             # length along the peg's x, then its square section
PEG_HOLE = 0.1                      # the hole's side: wider than the section, narrower than the length
PEG_PLATE = (0.46, 0.54)            # the plate's z extent
UPRIGHT = (0.0, math.pi / 2, 0.0)   # pitch pi/2: the peg's x along -z


def peg_se3():
    s = Scene("peg_se3", 3, """
peg_se3: a peg (0.3 x 0.06 x 0.06 m, its length along its own x) must pass a plate (z 0.46..0.54)
through a square hole 0.1 m wide. Upright (roll pitch yaw 0 pi/2 0: its length along z) it
passes with 0.04 m to spare; lying down (0 0 0) it cannot. The plate reaches past the bounds, so
the hole is the only way. Space SE3: init and goal are x y z roll pitch yaw; the planner plans
the slice of one orientation at a time (init's, or the one a client reports).
""", (0, 0, 0), (1, 1, 1), Robot("box", size=PEG), (0.3, 0.35, 0.2), (0.65, 0.7, 0.8),
              {"max-depth": 6}, robot_name="peg")
    s.space = "SE3"
    s.rpy = (UPRIGHT, UPRIGHT)
    lo, hi = 0.5 - PEG_HOLE / 2, 0.5 + PEG_HOLE / 2
    z0, z1 = PEG_PLATE
    s.add_box("plate-west", Box((-0.2, -0.2, z0), (lo, 1.2, z1)))
    s.add_box("plate-east", Box((hi, -0.2, z0), (1.2, 1.2, z1)))
    s.add_box("plate-south", Box((lo, -0.2, z0), (hi, lo, z1)))
    s.add_box("plate-north", Box((lo, hi, z0), (hi, 1.2, z1)))
    return s, verify_peg


def verify_peg(s):
    # Upright the peg is an axis-aligned box of its section by its length; lying, of its length
    # along x: the grid search of a translating box, once per orientation.
    lying = s.robot
    s.robot = Robot("box", size=(PEG[1], PEG[2], PEG[0]))
    ci, cg = check_query(s, 0.05)
    path, _ = Grid(s, 0.02).bfs(s.init, s.goal)
    require(path is not None, "no BFS path upright")
    inside = [p for p in path if PEG_PLATE[0] - PEG[0] / 2 < p[2] < PEG_PLATE[1] + PEG[0] / 2]
    require(inside and all(abs(p[0] - 0.5) < PEG_HOLE / 2 and abs(p[1] - 0.5) < PEG_HOLE / 2 for p in inside),
            "the upright path passes the plate outside the hole")
    s.robot = lying
    flat, reached = Grid(s, 0.02).bfs(s.init, s.goal)
    require(flat is None, "the peg passes lying down")
    return ("hole %.2f m for a %.2f x %.2f m section, %.2f m long; clearance init %.3f goal %.3f upright; BFS "
            "path %d steps upright; lying down: no path (%d points reachable)" %
            (PEG_HOLE, PEG[1], PEG[2], PEG[0], ci, cg, len(path) - 1, reached))


SCENES = [corridor2d, maze2d, serpentine2d, hole3d, blocked2d, narrow2d, doorway_se2, peg_se3]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=DEFAULT_OUT, help="output directory (default: configs/scenes)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    failed = 0
    for make in SCENES:
        scene, verify = make()
        try:
            summary = verify(scene)
        except CheckFailed as e:
            print("%-13s FAILED: %s" % (scene.name, e))
            failed += 1
            continue
        path = os.path.join(args.out, scene.name + ".xml")
        with open(path, "w", encoding="ascii", newline="\n") as f:
            f.write(scene.xml())
        for name, data in sorted(scene.extra_files.items()):
            with open(os.path.join(args.out, name), "wb") as f:
                f.write(data)
        print("%-13s %s" % (scene.name, summary))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
