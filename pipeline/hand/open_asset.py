"""The openly generated hand: MANO's arrays and topology, built from hand dimensions alone.

Nothing here is derived from the MANO model. The surface is a fixed-topology mesh (a palm
triangulated on a sphere with six holes, five finger tubes and a wrist stub) shrink-wrapped onto a
smooth signed-distance hand made of a rounded palm, a knuckle roll and tapered phalanges.
Axes follow MANO's convention: fingers along -x, palm facing -y, thumb towards +z.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import logging
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial import ConvexHull

from pipeline.core import atomic
from pipeline.hand import anatomy, sdf
from pipeline.hand import asset as asset_module
from pipeline.hand.asset import HandAsset, load_npz, save_npz

log = logging.getLogger("grasplat.hand")
SHIPPED = Path(__file__).with_name("open_hand.npz")  # the generated asset, shipped: every machine reads these bytes

NUM_VERTS = 778
OPEN_ASSET_NAME = "grasplat-open-hand"  # the asset's name: results computed with it say so
TIP_VERTICES = (745, 317, 444, 556, 673)  # thumb, index, middle, ring, pinky: MANO's (manopth) tip indices
RING = 10  # vertices around a finger
WRIST_RING = 16  # vertices around the wrist opening
SPACING = 0.0092  # target ring spacing along fingers, metres
CAP_RINGS = (0.7, 0.25)  # rings of the fingertip cap, in tip radii before the fingertip
SHAPE_SEED = 0
POSE_SEED = 7


@dataclass(frozen=True)
class HandDims:
    """Adult hand dimensions in metres; fingers in MANO chain order (index, middle, pinky, ring)."""

    palm_length: float = 0.090
    palm_width: float = 0.080
    wrist_width: float = 0.056
    palm_thickness: float = 0.027
    finger_spacing: float = 0.0205
    phalanges: tuple = ((0.040, 0.024, 0.021), (0.045, 0.028, 0.022), (0.032, 0.019, 0.019), (0.042, 0.027, 0.022))
    thumb: tuple = (0.042, 0.032, 0.027)
    finger_radius: tuple = (0.0087, 0.0090, 0.0074, 0.0084)
    thumb_radius: float = 0.0102


# The ten shape directions: (description, function of (dims, relative change)), one standard deviation each.
def _scaled(d: HandDims, f: float) -> HandDims:
    return HandDims(*[np.multiply(getattr(d, k.name), f).tolist() if isinstance(getattr(d, k.name), tuple)
                      else getattr(d, k.name) * f for k in dataclasses.fields(d)])


def _fingers(d: HandDims, f: np.ndarray) -> tuple:
    return tuple(tuple(x * f[i] for x in seg) for i, seg in enumerate(d.phalanges))


SHAPE_DIRECTIONS = (
    ("overall size", 0.06, lambda d, a: _scaled(d, 1 + a)),
    ("palm width", 0.05, lambda d, a: dataclasses.replace(d, palm_width=d.palm_width * (1 + a),
                                                          finger_spacing=d.finger_spacing * (1 + a))),
    ("finger length", 0.06, lambda d, a: dataclasses.replace(d, phalanges=_fingers(d, np.full(4, 1 + a)))),
    ("finger thickness", 0.08, lambda d, a: dataclasses.replace(
        d, finger_radius=tuple(r * (1 + a) for r in d.finger_radius), thumb_radius=d.thumb_radius * (1 + a))),
    ("palm length", 0.05, lambda d, a: dataclasses.replace(d, palm_length=d.palm_length * (1 + a))),
    ("palm thickness", 0.08, lambda d, a: dataclasses.replace(d, palm_thickness=d.palm_thickness * (1 + a))),
    ("thumb length", 0.07, lambda d, a: dataclasses.replace(d, thumb=tuple(x * (1 + a) for x in d.thumb))),
    ("index to ring ratio", 0.03, lambda d, a: dataclasses.replace(
        d, phalanges=_fingers(d, np.array([1 + a, 1.0, 1.0, 1 - a])))),
    ("pinky length", 0.07, lambda d, a: dataclasses.replace(d, phalanges=_fingers(d, np.array([1, 1, 1 + a, 1])))),
    ("wrist width", 0.06, lambda d, a: dataclasses.replace(d, wrist_width=d.wrist_width * (1 + a))),
)


@dataclass(frozen=True)
class Skeleton:
    """Designed joint positions and the tube paths of the five digits."""

    wrist: np.ndarray  # [3]
    paths: tuple  # five [4, 3] polylines: base, two inner joints, tip
    radii: tuple  # five (base, tip) radii
    thumb_cmc: np.ndarray  # [3]


def skeleton(d: HandDims) -> Skeleton:
    """Joint layout of a flat right hand with the middle knuckle at the origin."""
    s = d.finger_spacing
    z_mcp = s * np.array([1.0, 0.0, -2.0, -1.0]) + 0.3 * s
    x_mcp = np.array([0.003, 0.0, 0.014, 0.004]) * d.palm_length / 0.09
    fan = np.array([0.06, 0.0, -0.16, -0.07])
    paths, radii = [], []
    for i in range(4):
        direction = np.array([-np.cos(fan[i]), 0.0, np.sin(fan[i])])
        base = np.array([x_mcp[i], 0.0, z_mcp[i]])
        steps = np.cumsum([0.0, *d.phalanges[i]])
        paths.append(base + steps[:, None] * direction)
        radii.append((d.finger_radius[i], 0.8 * d.finger_radius[i]))
    wrist = np.array([d.palm_length, 0.0, 0.0])
    cmc = wrist + np.array([-0.26 * d.palm_length, -0.35 * d.palm_thickness, 0.30 * d.palm_width])
    meta_dir = _unit(np.array([-0.60, -0.30, 0.74]))
    digit_dir = _unit(np.array([-0.78, -0.22, 0.58]))
    mcp = cmc + d.thumb[0] * meta_dir
    start = cmc + 0.35 * d.thumb[0] * meta_dir
    paths.append(np.stack([start, mcp, mcp + d.thumb[1] * digit_dir, mcp + (d.thumb[1] + d.thumb[2]) * digit_dir]))
    radii.append((d.thumb_radius, 0.85 * d.thumb_radius))
    return Skeleton(wrist=wrist, paths=tuple(paths), radii=tuple(radii), thumb_cmc=cmc)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def hand_sdf(d: HandDims, sk: Skeleton):
    """Signed distance function of the smooth hand surface for skeleton sk."""
    finger_z = np.array([p[0, 2] for p in sk.paths[:4]])
    half_width = 0.5 * (finger_z.max() - finger_z.min()) + 0.9 * np.mean(d.finger_radius)
    center_z = 0.5 * (finger_z.max() + finger_z.min())
    x_front = 0.008
    x_back = sk.wrist[0] - 0.012
    palm = (np.array([0.5 * (x_front + x_back), 0.0, center_z]),
            np.array([0.5 * (x_back - x_front), 0.5 * d.palm_thickness, half_width]), 0.47 * d.palm_thickness)
    wrist_box = (sk.wrist + np.array([0.02, 0.0, 0.0]),
                 np.array([0.035, 0.47 * d.palm_thickness, 0.5 * d.wrist_width]), 0.45 * d.palm_thickness)
    knuckle = (sk.paths[0][0] + [0.004, 0, 0], sk.paths[2][0] + [0.004, 0, 0], 0.42 * d.palm_thickness,
               0.40 * d.palm_thickness)
    thenar = (sk.thumb_cmc, sk.paths[4][1], 0.6 * d.palm_thickness, d.thumb_radius)

    cones = []
    for path, (r0, r1) in zip(sk.paths, sk.radii, strict=True):
        ends = _radii_along(path, r0, r1)
        joints = [path[0], path[1], path[2], path[3] - ends[3] * _unit(path[3] - path[2])]
        cones += [(joints[k], joints[k + 1], ends[k], ends[k + 1]) for k in range(3)]

    def field(p: np.ndarray) -> np.ndarray:
        body = sdf.smooth_min(sdf.rounded_box(p, *palm), sdf.rounded_box(p, *wrist_box), 0.02)
        body = sdf.smooth_min(body, sdf.round_cone(p, *knuckle), 0.01)
        body = sdf.smooth_min(body, sdf.round_cone(p, *thenar), 0.012)
        digits = np.min([sdf.round_cone(p, *cone) for cone in cones], axis=0)
        return sdf.smooth_min(body, digits, 0.007)

    return field


def _radii_along(path: np.ndarray, r0: float, r1: float) -> np.ndarray:
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    return r0 + (r1 - r0) * arc / arc[-1]


def _palm_ellipsoid(d: HandDims, sk: Skeleton) -> tuple[np.ndarray, np.ndarray]:
    """Centre [3] and semi-axes [3] of the blob that seeds the palm vertices."""
    finger_z = np.array([p[0, 2] for p in sk.paths[:4]])
    half_width = 0.5 * (finger_z.max() - finger_z.min()) + np.mean(d.finger_radius)
    center = np.array([0.5 * sk.wrist[0], 0.0, 0.5 * (finger_z.max() + finger_z.min())])
    return center, np.array([0.5 * sk.wrist[0] + 0.012, 0.03, half_width + 0.01])


def _tangent_frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([0.0, 1.0, 0.0]) if abs(axis[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = _unit(np.cross(helper, axis))
    return e1, np.cross(axis, e1)


@dataclass(frozen=True)
class Topology:
    """Connectivity and seeding parameters shared by every shape of the open hand."""

    faces: np.ndarray  # [F, 3] before the tip permutation
    sphere: np.ndarray  # [P, 3] unit-sphere seeds of the palm points (interior, then hole rings)
    holes: tuple  # six (centre [3], angular radius, e1 [3], e2 [3]): wrist, then digits in chain order
    hole_rings: tuple  # six index arrays [n] into the vertex list
    wrist_boundary: np.ndarray  # [16] vertex indices of the open wrist ring
    digit_rings: tuple  # five lists of (vertex indices [RING], segment, fraction); ring 0 is the hole ring
    poles: np.ndarray  # [5] fingertip vertex indices, digits in chain order
    num_interior: int


def _hole_layout(d: HandDims, sk: Skeleton) -> tuple:
    center, semi = _palm_ellipsoid(d, sk)
    dirs = [_unit((sk.wrist - center) / semi)] + [_unit((p[0] - center) / semi) for p in sk.paths]
    holes = []
    for i, c in enumerate(dirs):
        if i == 0:
            radius = 0.5
        elif i == 5:
            radius = 0.26
        else:
            gaps = [np.arccos(np.clip(c @ o, -1, 1)) for j, o in enumerate(dirs[1:5], 1) if j != i]
            radius = min(sk.radii[i - 1][0] / semi[2], 0.42 * min(gaps))
        holes.append((c, radius, *_tangent_frame(c)))
    return tuple(holes)


def _ring_on_sphere(hole: tuple, n: int) -> np.ndarray:
    c, radius, e1, e2 = hole
    phi = 2 * np.pi * np.arange(n) / n
    return np.cos(radius) * c + np.sin(radius) * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)


def _interior_points(holes: tuple, count: int) -> np.ndarray:
    """Exactly count Fibonacci-sphere points [count, 3] outside every hole (with a margin)."""
    free = 1.0 - sum((1 - np.cos(h[1])) / 2 for h in holes)
    guess = int(count / free)
    for m in sorted(range(max(count, guess - 300), guess + 300), key=lambda m: abs(m - guess)):
        i = np.arange(m) + 0.5
        z = 1 - 2 * i / m
        theta = np.pi * (1 + 5**0.5) * i
        pts = np.stack([np.sqrt(1 - z**2) * np.cos(theta), np.sqrt(1 - z**2) * np.sin(theta), z], axis=1)
        margin = 0.45 * np.sqrt(4 * np.pi / m)
        ok = np.ones(m, dtype=bool)
        for c, radius, _, _ in holes:
            ok &= pts @ c < np.cos(radius + margin)
        if ok.sum() == count:
            return pts[ok]
    raise RuntimeError(f"no Fibonacci sphere leaves exactly {count} palm points")


def _digit_ring_params(path: np.ndarray, tip_radius: float) -> list:
    """(segment, fraction) of every ring along a digit, base ring first; segment 3 holds the tip cap rings."""
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    lengths[2] -= CAP_RINGS[0] * tip_radius
    params = []
    for k in range(3):
        n = max(2, int(round(lengths[k] / SPACING)))
        params += [(k, j / n) for j in range(n)]
    return params + [(3, c) for c in CAP_RINGS]


def _sphere_faces(sphere: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Outward faces [F, 3] of the hull of sphere [P, 3], with each hole ring's own cap removed."""
    hull = ConvexHull(sphere)
    if len(hull.vertices) != len(sphere):
        raise RuntimeError("a palm seed point fell inside the hull")
    faces = hull.simplices.copy()
    normal = np.cross(sphere[faces[:, 1]] - sphere[faces[:, 0]], sphere[faces[:, 2]] - sphere[faces[:, 0]])
    flip = (normal * sphere[faces[:, 0]]).sum(axis=1) < 0
    faces[flip] = faces[flip][:, ::-1]
    lab = labels[faces]
    cap = (lab[:, 0] >= 0) & (lab[:, 0] == lab[:, 1]) & (lab[:, 1] == lab[:, 2])
    return faces[~cap]


def _tube_faces(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Faces [2n, 3] joining ring a [n] to the next ring b [n] along the outward direction."""
    a1, b1 = np.roll(a, -1), np.roll(b, -1)
    return np.concatenate([np.stack([a, a1, b1], axis=1), np.stack([a, b1, b], axis=1)])


def _cap_faces(ring: np.ndarray, pole: int) -> np.ndarray:
    return np.stack([ring, np.roll(ring, -1), np.full(len(ring), pole)], axis=1)


@functools.lru_cache(maxsize=1)
def topology() -> Topology:
    """The open hand's fixed connectivity, laid out from the default dimensions."""
    d = HandDims()
    sk = skeleton(d)
    holes = _hole_layout(d, sk)
    sizes = [WRIST_RING] + [RING] * 5
    params = [_digit_ring_params(p, r[1]) for p, r in zip(sk.paths, sk.radii, strict=True)]
    num_tube = sum(len(p) - 1 for p in params) * RING + 5 + WRIST_RING
    num_interior = NUM_VERTS - num_tube - sum(sizes)
    rings = [_ring_on_sphere(h, n) for h, n in zip(holes, sizes, strict=True)]
    sphere = np.vstack([_interior_points(holes, num_interior)] + rings)
    starts = num_interior + np.cumsum([0] + sizes[:-1])
    hole_rings = tuple(np.arange(s, s + n) for s, n in zip(starts, sizes, strict=True))
    labels = np.full(len(sphere), -1)
    for i, ring in enumerate(hole_rings):
        labels[ring] = i
    faces = [_sphere_faces(sphere, labels)]
    nxt = len(sphere)
    boundary = np.arange(nxt, nxt + WRIST_RING)
    nxt += WRIST_RING
    faces.append(_tube_faces(hole_rings[0], boundary))
    digit_rings = []
    for i, digit in enumerate(params):
        rings = [(hole_rings[i + 1], *digit[0])]
        for k, t in digit[1:]:
            rings.append((np.arange(nxt, nxt + RING), k, t))
            faces.append(_tube_faces(rings[-2][0], rings[-1][0]))
            nxt += RING
        digit_rings.append(rings)
    poles = np.arange(nxt, nxt + 5)
    faces += [_cap_faces(rings[-1][0], int(p)) for rings, p in zip(digit_rings, poles, strict=True)]
    if nxt + 5 != NUM_VERTS:
        raise RuntimeError(f"open hand layout has {nxt + 5} vertices, not {NUM_VERTS}")
    return Topology(faces=np.concatenate(faces), sphere=sphere, holes=holes, hole_rings=hole_rings,
                    wrist_boundary=boundary, digit_rings=tuple(digit_rings), poles=poles, num_interior=num_interior)


def _ring_frame(hole: tuple, semi: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frame around axis whose first vector follows the hole frame's, so rings do not twist."""
    e1 = semi * hole[2]
    u1 = _unit(e1 - (e1 @ axis) * axis)
    return u1, np.cross(axis, u1)


def _digit_station(path: np.ndarray, radii: tuple, k: int, t: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre [3], axis [3] and radius of the ring at fraction t of segment k (3: cap ring t tip radii back)."""
    ends = _radii_along(path, *radii)
    direction = _unit(np.diff(path, axis=0))
    if k == 3:
        return path[3] - t * ends[3] * direction[2], direction[2], ends[3] * np.sqrt(1 - (1 - t) ** 2)
    stop = path[3] - CAP_RINGS[0] * ends[3] * direction[2] if k == 2 else path[k + 1]
    center = path[k] + t * (stop - path[k])
    axis = _unit(direction[k] + direction[k - 1]) if (k > 0 and t == 0) else direction[k]
    arc = np.linalg.norm(center - path[0]) / np.linalg.norm(path[3] - path[0])
    return center, axis, ends[0] + (ends[3] - ends[0]) * arc


def _circle(center: np.ndarray, u1: np.ndarray, u2: np.ndarray, radius, n: int) -> np.ndarray:
    phi = 2 * np.pi * np.arange(n) / n
    return center + radius * (np.cos(phi)[:, None] * u1 + np.sin(phi)[:, None] * u2)


def _seed_positions(d: HandDims, sk: Skeleton, topo: Topology) -> tuple[np.ndarray, np.ndarray]:
    """Initial vertex positions [778, 3] before shrink-wrapping, and each digit vertex's ring axis [778, 3]."""
    v, axes = np.zeros((NUM_VERTS, 3)), np.zeros((NUM_VERTS, 3))
    center, semi = _palm_ellipsoid(d, sk)
    v[:len(topo.sphere)] = center + topo.sphere * semi
    x = np.array([1.0, 0.0, 0.0])
    u1, u2 = _ring_frame(topo.holes[0], semi, x)
    scale = np.array([0.0, 0.5 * d.palm_thickness, 0.5 * d.wrist_width])
    for ring, dx in ((topo.hole_rings[0], -0.008), (topo.wrist_boundary, 0.008)):
        v[ring] = sk.wrist + dx * x + _circle(np.zeros(3), u1, u2, 1.0, WRIST_RING) * scale
    for i, rings in enumerate(topo.digit_rings):
        for ring, k, t in rings[1:]:
            c, axes[ring], radius = _digit_station(sk.paths[i], sk.radii[i], k, t)
            v[ring] = _circle(c, *_ring_frame(topo.holes[i + 1], semi, axes[ring[0]]), radius, RING)
        c, axis, radius = _digit_station(sk.paths[i], sk.radii[i], *rings[0][1:])
        v[rings[0][0]] = _circle(c, *_ring_frame(topo.holes[i + 1], semi, axis), radius, RING)
        v[topo.poles[i]] = sk.paths[i][3]
    return v, axes


def _neighbour_mean_matrix(faces: np.ndarray, n: int) -> np.ndarray:
    adj = np.zeros((n, n))
    for a, b in ((0, 1), (1, 2), (2, 0)):
        adj[faces[:, a], faces[:, b]] = 1.0
        adj[faces[:, b], faces[:, a]] = 1.0
    return adj / adj.sum(axis=1, keepdims=True)


def _project(v: np.ndarray, field, steps: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps of points v [N, 3] onto the zero set of field; also returns unit normals."""
    for _ in range(steps):
        f, g = sdf.value_and_gradient(field, v)
        v = v - (f / np.maximum((g * g).sum(axis=1), 1e-12))[:, None] * g
    g = sdf.value_and_gradient(field, v)[1]
    return v, g / np.linalg.norm(g, axis=1, keepdims=True)


def geometry(d: HandDims, start: np.ndarray | None = None, iterations: int = 40) -> np.ndarray:
    """Template vertices [778, 3] of the open hand with dimensions d, shrink-wrapped from start or the seeds.

    Each step projects onto the smooth hand and relaxes vertices along the surface; digit rings relax
    only around their axis, so they keep their stations (and round fingertips) along the digit.
    """
    topo = topology()
    sk = skeleton(d)
    field = hand_sdf(d, sk)
    mean = _neighbour_mean_matrix(topo.faces, NUM_VERTS)
    free = np.ones((NUM_VERTS, 1))
    free[np.concatenate([topo.wrist_boundary, topo.poles])] = 0.0
    seeds, axes = _seed_positions(d, sk, topo)
    v = seeds if start is None else start
    for _ in range(iterations):
        v, n = _project(v, field)
        lap = mean @ v - v
        lap -= (lap * axes).sum(axis=1, keepdims=True) * axes
        lap -= (lap * n).sum(axis=1, keepdims=True) * n
        v = v + 0.5 * free * lap
    return _project(v, field, steps=3)[0]


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


_BASE_BLEND = (0.008, 0.008, 0.008, 0.008, 0.016)  # metres of blending at each digit's base, thumb widest
_JOINT_BLEND = 0.005


def _digit_arc(topo: Topology, sk: Skeleton, i: int) -> list[float]:
    """Arc length (metres, default dimensions) of every ring of digit i from its base ring."""
    return [float(np.linalg.norm(_digit_station(sk.paths[i], sk.radii[i], k, t)[0] - sk.paths[i][0]))
            for _, k, t in topo.digit_rings[i]]


def skinning_weights(topo: Topology) -> np.ndarray:
    """Linear blend skinning weights [778, 16], each row summing to one."""
    d = HandDims()
    sk = skeleton(d)
    semi = _palm_ellipsoid(d, sk)[1]
    w = np.zeros((NUM_VERTS, 16))
    palm = np.arange(len(topo.sphere))
    pull = np.zeros((len(palm), 5))
    for i in range(5):
        c, radius = topo.holes[i + 1][:2]
        outside = (np.arccos(np.clip(topo.sphere @ c, -1, 1)) - radius) * semi[2]
        pull[:, i] = _smoothstep((_BASE_BLEND[i] - np.maximum(outside, 0)) / (2 * _BASE_BLEND[i]))
    pull /= np.maximum(pull.sum(axis=1, keepdims=True), 1.0)
    w[palm, 0] = 1.0 - pull.sum(axis=1)
    w[topo.wrist_boundary, 0] = 1.0
    for i, chain in enumerate(anatomy.CHAINS):
        w[palm, chain[0]] += pull[:, i]
        arc = _digit_arc(topo, sk, i)
        starts = [0.0] + [s for (_, k, t), s in zip(topo.digit_rings[i], arc, strict=True) if t == 0 and k > 0]
        for (ring, _, _), s in zip(topo.digit_rings[i][1:], arc[1:], strict=True):
            blend = [_BASE_BLEND[i]] + [_JOINT_BLEND] * 2
            ramps = [float(_smoothstep((s - s0 + b) / (2 * b))) for s0, b in zip(starts, blend, strict=True)]
            t = [1.0] + ramps + [0.0]
            w[ring] = 0.0
            w[ring, 0] = t[0] - t[1]
            for pos, j in enumerate(chain):
                w[ring, j] = t[pos + 1] - t[pos + 2]
        w[topo.poles[i]] = 0.0
        w[topo.poles[i], chain[2]] = 1.0
    return w


def joint_regressor(topo: Topology) -> np.ndarray:
    """Regressor [16, 778]: each joint is the centroid of the vertex ring that circles it."""
    reg = np.zeros((16, NUM_VERTS))
    wrist = np.concatenate([topo.hole_rings[0], topo.wrist_boundary])
    reg[0, wrist] = 1.0 / len(wrist)
    for i, chain in enumerate(anatomy.CHAINS):
        joint_rings = [r for r, k, t in topo.digit_rings[i] if t == 0]
        for j, ring in zip(chain, joint_rings, strict=True):
            reg[j, ring] = 1.0 / len(ring)
    return reg


def _tip_permutation(topo: Topology) -> np.ndarray:
    """Vertex order (new index -> old index) that puts each fingertip pole at MANO's tip index."""
    order = np.arange(NUM_VERTS)
    slots = (1, 2, 4, 3, 0)  # chain digit -> position in TIP_VERTICES
    for pole, slot in zip(topo.poles, slots, strict=True):
        here = int(np.flatnonzero(order == pole)[0])
        target = TIP_VERTICES[slot]
        order[here], order[target] = order[target], order[here]
    return order


def _rewrap(d: HandDims, offset: np.ndarray) -> np.ndarray:
    """Geometry for d, started from its seeds moved by the base hand's seed-to-surface offset [778, 3]."""
    return geometry(d, _seed_positions(d, skeleton(d), topology())[0] + offset, iterations=10)


def generator_fingerprint() -> str:
    """SHA-256 of the generator's sources: an asset file written by another version of them is not used."""
    h = hashlib.sha256()
    for module in (sdf, anatomy, asset_module, sys.modules[__name__]):
        h.update(Path(module.__file__).read_bytes())
    return h.hexdigest()


def _cache_path() -> Path:
    """Cache file keyed by the generator's source and the numeric libraries it depends on."""
    h = hashlib.sha256(f"{np.__version__} {scipy.__version__} {generator_fingerprint()}".encode())
    root = Path(os.environ.get("GRASPLAT_CACHE_DIR") or Path.home() / ".cache" / "grasplat")
    return root / f"open_hand-{h.hexdigest()[:16]}.npz"


def write_shipped(asset: HandAsset, path: Path = SHIPPED) -> None:
    """The asset as the file the package ships (compressed, with the generator's fingerprint), atomically."""
    buf = io.BytesIO()
    np.savez_compressed(buf, name=np.array(asset.name), generator=np.array(generator_fingerprint()),
                        **asset.arrays())
    atomic.write_bytes(Path(path), buf.getvalue())


def shipped_asset(path: Path = SHIPPED) -> HandAsset | None:
    """The shipped asset, or None when the file is missing or another generator wrote it."""
    if not Path(path).is_file():
        return None
    with np.load(path, allow_pickle=False) as data:
        if str(data["generator"]) != generator_fingerprint():
            return None
    return load_npz(path)


@functools.lru_cache(maxsize=1)
def build_open_asset() -> HandAsset:
    """The open hand asset: the shipped file, so that every machine reads the same arrays (generated with another
    CPU's BLAS kernels they would differ in their last bits); generated and cached in the user cache when the
    generator has changed since the file was written."""
    shipped = shipped_asset()
    if shipped is not None:
        return shipped
    log.warning("%s was written by another version of the generator: generating the open hand asset (run "
                "`python -m tools.open_hand` to ship the new one)", SHIPPED)
    path = _cache_path()
    if path.is_file():
        return load_npz(path)
    asset = generate_open_asset()
    try:
        save_npz(asset, path)
    except OSError:
        pass  # an unwritable cache only costs regeneration time
    return asset


def generate_open_asset() -> HandAsset:
    """The open hand asset, generated deterministically from HandDims()."""
    topo = topology()
    base = HandDims()
    v = geometry(base)
    offset = v - _seed_positions(base, skeleton(base), topo)[0]
    dirs = [(_rewrap(f(base, sd), offset) - _rewrap(f(base, -sd), offset)) / 2 for _, sd, f in SHAPE_DIRECTIONS]
    weights, reg = skinning_weights(topo), joint_regressor(topo)
    order = _tip_permutation(topo)
    inverse = np.argsort(order)
    reg = reg[:, order]
    template = v[order]
    frames = anatomy.joint_frames(reg @ template)
    mean, components = anatomy.pose_pca(anatomy.sample_synergy_poses(frames, 4000, POSE_SEED))
    return HandAsset(
        name=OPEN_ASSET_NAME, v_template=template, faces=inverse[topo.faces], J_regressor=reg,
        weights=weights[order], shapedirs=np.stack(dirs, axis=-1)[order], posedirs=np.zeros((NUM_VERTS, 3, 135)),
        parents=np.array(anatomy.PARENTS), hands_mean=mean, hands_components=components,
        tip_vertices=np.array(TIP_VERTICES))
