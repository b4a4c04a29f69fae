#!/usr/bin/env python3
"""Sanity checks for urdf/panda_spoon.urdf (numpy + xml.etree only).

Checks (exit code 1 if any fails):
  * the links/joints form one tree rooted at panda_link0, with the expected names and joint types;
  * panda_joint1..7 are revolute about local z with Franka's FER position/velocity/torque limits;
  * forward kinematics from the URDF joint chain equals the modified-DH (Craig) chain of the Franka
    "Robot and interface specifications" page, for the frames of link1..link7 and the flange (link8),
    at 1000 random configurations within the limits (tolerance 1e-9 m and 1e-9 rad);
  * masses are positive (link0..7 equal franka_description inertials.yaml), inertia tensors are positive
    definite and satisfy the triangle inequality, and every tensor equals the one recomputed here from the
    link's own collision primitives (the rule stated in the URDF header);
  * visual and collision geometry are identical primitives (no meshes);
  * spoon: the tray's up normal is -z of the flange, the tray is a floor with walls on all four sides,
    and at the typical pose q_typ the tray is horizontal and opens upward, and neither the spoon nor a ball
    resting in it touches the arm.

Usage: python3 urdf/check_fk.py [path/to/panda_spoon.urdf]
"""
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

URDF = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "panda_spoon.urdf")
PI = np.pi

# ---- reference data (Franka docs "Robot and interface specifications"; franka_description inertials.yaml) ----
DH = [  # (a_{i-1}, d_i, alpha_{i-1}) for joints 1..7, then the flange (theta = 0)
    (0.0, 0.333, 0.0), (0.0, 0.0, -PI / 2), (0.0, 0.316, PI / 2), (0.0825, 0.0, PI / 2),
    (-0.0825, 0.384, -PI / 2), (0.0, 0.0, PI / 2), (0.088, 0.0, PI / 2)]
FLANGE_D = 0.107
LIMITS = {  # lower, upper, velocity, effort
    1: (-2.8973, 2.8973, 2.175, 87.0), 2: (-1.7628, 1.7628, 2.175, 87.0), 3: (-2.8973, 2.8973, 2.175, 87.0),
    4: (-3.0718, -0.0698, 2.175, 87.0), 5: (-2.8973, 2.8973, 2.61, 12.0), 6: (-0.0175, 3.7525, 2.61, 12.0),
    7: (-2.8973, 2.8973, 2.61, 12.0)}
MASSES = {"panda_link0": 2.3966, "panda_link1": 2.7907, "panda_link2": 2.5420, "panda_link3": 2.2513,
          "panda_link4": 2.2037, "panda_link5": 2.2855, "panda_link6": 1.353, "panda_link7": 0.35973}
Q_TYP = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
Q_HOME = np.array([0.0, -PI / 4, 0.0, -3 * PI / 4, 0.0, PI / 2, PI / 4])
BALL_R = 0.02
ARM = [f"panda_link{i}" for i in range(8)]

failures = []


def check(ok, msg):
    if not ok:
        failures.append(msg)
        print("FAIL:", msg)
    return ok


# ---------------------------------------------------------------- math helpers
def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rpy_R(rpy):  # URDF: fixed-axis roll, pitch, yaw  ->  R = Rz(y) Ry(p) Rx(r)
    return rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0])


def hom(R=np.eye(3), p=(0, 0, 0)):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def axis_angle_R(axis, q):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(q) * K + (1 - np.cos(q)) * (K @ K)


def rot_err(R1, R2):  # rotation angle of R1^T R2, accurate near zero
    return 2 * np.arcsin(min(1.0, np.linalg.norm(R1 - R2) / (2 * np.sqrt(2))))


def rl(x, n=4):  # rounded list for printing, without "-0.0"
    return (np.round(np.asarray(x, float), n) + 0.0).tolist()


def vec(s, n=3):
    v = [float(x) for x in s.split()]
    assert len(v) == n, s
    return np.array(v)


# ---------------------------------------------------------------- parse
root = ET.parse(URDF).getroot()
check(root.tag == "robot" and root.get("name") == "panda_spoon", "robot element named panda_spoon")


def parse_origin(el):
    o = el.find("origin") if el is not None else None
    if o is None:
        return np.zeros(3), np.zeros(3)
    return vec(o.get("xyz", "0 0 0")), vec(o.get("rpy", "0 0 0"))


def parse_geom(g):
    (shape,) = list(g)
    if shape.tag == "cylinder":
        return ("cylinder", float(shape.get("radius")), float(shape.get("length")))
    if shape.tag == "sphere":
        return ("sphere", float(shape.get("radius")))
    if shape.tag == "box":
        return ("box", tuple(vec(shape.get("size"))))
    return (shape.tag,)


links = {}
for l in root.findall("link"):
    name = l.get("name")
    check(name not in links, f"duplicate link {name}")
    prims = {}
    for kind in ("visual", "collision"):
        lst = []
        for el in l.findall(kind):
            xyz, rpy = parse_origin(el)
            lst.append((parse_geom(el.find("geometry")), xyz, rpy))
        prims[kind] = lst
    inert = l.find("inertial")
    links[name] = dict(prims=prims, inertial=inert)

joints = {}
for j in root.findall("joint"):
    name = j.get("name")
    check(name not in joints, f"duplicate joint {name}")
    xyz, rpy = parse_origin(j)
    ax = j.find("axis")
    lim = j.find("limit")
    joints[name] = dict(type=j.get("type"), parent=j.find("parent").get("link"), child=j.find("child").get("link"),
                        T=hom(rpy_R(rpy), xyz), axis=vec(ax.get("xyz")) if ax is not None else np.array([1.0, 0, 0]),
                        limit=None if lim is None else {k: float(lim.get(k)) for k in ("lower", "upper", "velocity", "effort") if lim.get(k) is not None})

# ---------------------------------------------------------------- tree
print(f"URDF: {URDF}\n  {len(links)} links, {len(joints)} joints")
parent_of = {}
for jn, j in joints.items():
    check(j["parent"] in links and j["child"] in links, f"{jn}: parent/child link exists")
    check(j["child"] not in parent_of, f"{j['child']} has a single parent joint")
    parent_of[j["child"]] = jn
roots = [l for l in links if l not in parent_of]
check(roots == ["panda_link0"], f"single root panda_link0 (found {roots})")
children = {l: [] for l in links}
for jn, j in joints.items():
    children[j["parent"]].append(j["child"])
seen, stack = set(), ["panda_link0"]
while stack:
    l = stack.pop()
    check(l not in seen, f"cycle at {l}")
    seen.add(l)
    stack.extend(children.get(l, []))
check(seen == set(links) and len(joints) == len(links) - 1, "all links reachable from panda_link0, |joints| = |links|-1")
expected_links = ARM + ["panda_link8", "spoon", "spoon_bowl_center"]
check(set(expected_links) <= set(links), "links panda_link0..8, spoon, spoon_bowl_center present")
chain_ok = True
for i in range(1, 8):
    j = joints.get(f"panda_joint{i}")
    chain_ok &= check(j is not None and j["type"] == "revolute" and j["parent"] == f"panda_link{i-1}"
                      and j["child"] == f"panda_link{i}" and np.allclose(j["axis"], [0, 0, 1], atol=0),
                      f"panda_joint{i}: revolute link{i-1}->link{i} about local z")
for jn, p, c in (("panda_joint8", "panda_link7", "panda_link8"), ("spoon_joint", "panda_link8", "spoon"),
                 ("spoon_bowl_center_joint", "spoon", "spoon_bowl_center")):
    j = joints.get(jn)
    chain_ok &= check(j is not None and j["type"] == "fixed" and j["parent"] == p and j["child"] == c, f"{jn}: fixed {p}->{c}")
if not chain_ok:
    sys.exit(1)
print("  tree rooted at panda_link0: OK")

# ---------------------------------------------------------------- limits
for i, (lo, hi, vel, eff) in LIMITS.items():
    lim = joints[f"panda_joint{i}"]["limit"]
    check(lim is not None and abs(lim["lower"] - lo) < 1e-12 and abs(lim["upper"] - hi) < 1e-12
          and abs(lim["velocity"] - vel) < 1e-12 and abs(lim["effort"] - eff) < 1e-12,
          f"panda_joint{i} limits {lim} != lower {lo} upper {hi} velocity {vel} effort {eff}")
print("  joint limits match the FER table: " + ("OK" if not failures else "see failures"))


# ---------------------------------------------------------------- FK
def fk_urdf(q, link):
    """World pose of `link`; q = angles of panda_joint1..7 (other movable joints: none)."""
    T = np.eye(4)
    while link in parent_of:
        j = joints[parent_of[link]]
        M = j["T"]
        if j["type"] in ("revolute", "continuous"):
            i = int(parent_of[link].replace("panda_joint", ""))
            M = M @ hom(axis_angle_R(j["axis"], q[i - 1]))
        elif j["type"] != "fixed":
            raise ValueError(j["type"])
        T = M @ T
        link = j["parent"]
    return T


def tx(a):
    return hom(p=(a, 0, 0))


def tz(d):
    return hom(p=(0, 0, d))


def fk_dh(q):
    """Frames 1..7 and the flange from the modified-DH table: T_i = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    T, frames = np.eye(4), []
    for (a, d, alpha), th in zip(DH, q):
        T = T @ hom(rot_x(alpha)) @ tx(a) @ hom(rot_z(th)) @ tz(d)
        frames.append(T)
    frames.append(T @ tz(FLANGE_D))
    return frames


rng = np.random.default_rng(20240601)
lo = np.array([LIMITS[i][0] for i in range(1, 8)])
hi = np.array([LIMITS[i][1] for i in range(1, 8)])
qs = lo + (hi - lo) * rng.random((1000, 7))
max_p = max_r = max_p_all = max_r_all = 0.0
max_up = 0.0
for q in qs:
    ref = fk_dh(q)
    for k, Tr in enumerate(ref):
        Tu = fk_urdf(q, f"panda_link{k + 1}")
        ep, er = np.linalg.norm(Tu[:3, 3] - Tr[:3, 3]), rot_err(Tu[:3, :3], Tr[:3, :3])
        max_p_all, max_r_all = max(max_p_all, ep), max(max_r_all, er)
        if k == 7:
            max_p, max_r = max(max_p, ep), max(max_r, er)
    # invariant: tray up normal (z of spoon_bowl_center) == -z of the flange
    up = fk_urdf(q, "spoon_bowl_center")[:3, 2]
    max_up = max(max_up, np.linalg.norm(up + ref[7][:3, 2]))
print(f"  FK URDF vs modified DH, 1000 random q within limits:")
print(f"    flange (panda_link8): max position error {max_p:.3e} m, max rotation error {max_r:.3e} rad")
print(f"    all frames link1..link8: max position error {max_p_all:.3e} m, max rotation error {max_r_all:.3e} rad")
check(max_p_all < 1e-9 and max_r_all < 1e-9, "FK discrepancy < 1e-9")
check(max_up < 1e-12, f"tray up normal == -flange z at all samples (max deviation {max_up:.2e})")
T_home = fk_urdf(Q_HOME, "panda_link8")
print(f"    flange at the Franka home pose {rl(Q_HOME)}: {rl(T_home[:3, 3], 5)}")


# ---------------------------------------------------------------- inertia
def solids(prims):
    """Same rule as the URDF header: a sphere of equal radius centred on a cylinder end cap is that
    cylinder's outward hemisphere; other spheres, boxes, cylinders are full solids."""
    out, used = [], set()
    for g, xyz, rpy in prims:
        if g[0] == "cylinder":
            R = rpy_R(rpy)
            ax = R[:, 2]
            out.append(("cyl", g[1], g[2], xyz, R))
            for sgn in (-1, 1):
                end = xyz + sgn * ax * g[2] / 2
                for k, (g2, xyz2, _) in enumerate(prims):
                    if k not in used and g2[0] == "sphere" and abs(g2[1] - g[1]) < 1e-12 and np.linalg.norm(xyz2 - end) < 1e-9:
                        used.add(k)
                        out.append(("hemi", g[1], end, sgn * ax))
                        break
    for k, (g, xyz, rpy) in enumerate(prims):
        if g[0] == "sphere" and k not in used:
            out.append(("sphere", g[1], xyz))
        elif g[0] == "box":
            out.append(("box", np.array(g[1]), xyz, rpy_R(rpy)))
    return out


def unit_props(s):  # volume, centroid, central inertia for density 1, in the link frame
    if s[0] == "cyl":
        _, r, L, c, R = s
        V = PI * r * r * L
        return V, c, R @ (V * np.diag([(3 * r * r + L * L) / 12] * 2 + [r * r / 2])) @ R.T
    if s[0] == "hemi":
        _, r, base, n = s
        V = 2 / 3 * PI * r ** 3
        It, Ia = 83 / 320 * V * r * r, 2 / 5 * V * r * r
        return V, base + n * 3 * r / 8, It * np.eye(3) + (Ia - It) * np.outer(n, n)
    if s[0] == "sphere":
        _, r, c = s
        V = 4 / 3 * PI * r ** 3
        return V, c, 2 / 5 * V * r * r * np.eye(3)
    _, (a, b, d), c, R = s
    V = a * b * d
    return V, c, R @ (V / 12 * np.diag([b * b + d * d, a * a + d * d, a * a + b * b])) @ R.T


def shape_mass_props(prims, mass):
    P = [unit_props(s) for s in solids(prims)]
    V = sum(p[0] for p in P)
    com = sum(p[0] * p[1] for p in P) / V
    I = sum(p[2] + p[0] * ((p[1] - com) @ (p[1] - com) * np.eye(3) - np.outer(p[1] - com, p[1] - com)) for p in P)
    return com, I * mass / V, mass / V


print("  inertials (mass kg | CoM in link frame | principal moments kg m^2 | shape density):")
total = 0.0
for name, L in links.items():
    el = L["inertial"]
    if not check(el is not None, f"{name} has an <inertial>"):
        continue
    m = float(el.find("mass").get("value"))
    xyz, rpy = parse_origin(el)
    a = {k: float(el.find("inertia").get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    I = np.array([[a["ixx"], a["ixy"], a["ixz"]], [a["ixy"], a["iyy"], a["iyz"]], [a["ixz"], a["iyz"], a["izz"]]])
    ev = np.linalg.eigvalsh(I)
    total += m
    check(m > 0, f"{name}: mass > 0")
    if name in MASSES:
        check(abs(m - MASSES[name]) < 1e-12, f"{name}: mass {m} == franka_description {MASSES[name]}")
    check(ev[0] > 0, f"{name}: inertia positive definite (eigenvalues {ev})")
    check(ev[0] + ev[1] >= ev[2] * (1 - 1e-9), f"{name}: triangle inequality on principal moments {ev}")
    extra = ""
    coll = L["prims"]["collision"]
    if coll:
        com_s, I_s, rho = shape_mass_props(coll, m)
        I_link = rpy_R(rpy) @ I @ rpy_R(rpy).T
        check(np.abs(I_link - I_s).max() <= 1e-6 * ev[2], f"{name}: inertia equals the one computed from its primitives")
        if name not in MASSES:  # our own parts: CoM must be the shape centroid
            check(np.linalg.norm(xyz - com_s) < 1e-9, f"{name}: inertial origin at the shape centroid {com_s}")
        extra = f" | {rho:6.0f} kg/m^3, shape centroid {rl(com_s)}"
    print(f"    {name:18s} {m:8.5f} | {rl(xyz, 5)} | {np.array2string(ev, precision=3)}{extra}")
print(f"    total mass {total:.4f} kg")


# ---------------------------------------------------------------- geometry: primitives only, visual == collision
def same_prims(A, B):
    return len(A) == len(B) and all(ga == gb and np.allclose(xa, xb, atol=1e-12) and np.allclose(ra, rb, atol=1e-12)
                                    for (ga, xa, ra), (gb, xb, rb) in zip(A, B))


for name, L in links.items():
    for kind in ("visual", "collision"):
        for g, _, _ in L["prims"][kind]:
            check(g[0] in ("cylinder", "sphere", "box"), f"{name} {kind}: primitive geometry only (found {g[0]})")
    check(same_prims(L["prims"]["visual"], L["prims"]["collision"]), f"{name}: visual and collision geometry identical")
check(not links["spoon_bowl_center"]["prims"]["collision"] and not links["spoon_bowl_center"]["prims"]["visual"],
      "spoon_bowl_center is frame-only")


# ---------------------------------------------------------------- signed distance helpers
def prim_pose(link_T, xyz, rpy):
    return link_T @ hom(rpy_R(rpy), xyz)


def sdf(g, T, P):
    """Signed distance from world points P (n,3) to primitive g with world pose T."""
    Pl = (P - T[:3, 3]) @ T[:3, :3]
    if g[0] == "sphere":
        return np.linalg.norm(Pl, axis=1) - g[1]
    if g[0] == "box":
        q = np.abs(Pl) - np.array(g[1]) / 2
    else:  # cylinder along local z
        q = np.stack([np.linalg.norm(Pl[:, :2], axis=1) - g[1], np.abs(Pl[:, 2]) - g[2] / 2], axis=1)
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


def box_surface(g, T, h=0.001):
    s = np.array(g[1]) / 2
    pts = []
    for ax in range(3):
        u, v = [k for k in range(3) if k != ax]
        gu = np.linspace(-s[u], s[u], max(2, int(np.ceil(2 * s[u] / h)) + 1))
        gv = np.linspace(-s[v], s[v], max(2, int(np.ceil(2 * s[v] / h)) + 1))
        U, Vv = np.meshgrid(gu, gv)
        for sign in (-1, 1):
            p = np.zeros((U.size, 3))
            p[:, u], p[:, v], p[:, ax] = U.ravel(), Vv.ravel(), sign * s[ax]
            pts.append(p)
    P = np.concatenate(pts)
    return P @ T[:3, :3].T + T[:3, 3]


# ---------------------------------------------------------------- spoon / tray geometry in the bowl frame
T_s_b = fk_urdf(np.zeros(7), "spoon_bowl_center")
T_s_spoon = fk_urdf(np.zeros(7), "spoon")
B_from_spoon = np.linalg.inv(T_s_b) @ T_s_spoon
spoon_prims = links["spoon"]["prims"]["collision"]
boxes = []
for g, xyz, rpy in spoon_prims:
    check(g[0] == "box", "spoon is made of boxes")
    T = B_from_spoon @ hom(rpy_R(rpy), xyz)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * np.array(g[1]) / 2
    c = corners @ T[:3, :3].T + T[:3, 3]
    boxes.append((c.min(axis=0), c.max(axis=0)))  # AABB in the bowl frame (boxes are axis-aligned there)
below = [b for b in boxes if b[1][2] <= 1e-12 and b[0][0] <= 0 <= b[1][0] and b[0][1] <= 0 <= b[1][1]]
check(len(below) == 1 and abs(below[0][1][2]) < 1e-12, "exactly one floor box whose top face is the bowl frame's z=0 plane")
walls = {}
for d, (axis, sign) in {"+x": (0, 1), "-x": (0, -1), "+y": (1, 1), "-y": (1, -1)}.items():
    other = 1 - axis
    hits = [b for b in boxes if b[0][2] >= -1e-12 and b[1][2] > 0 and b[0][other] <= 0 <= b[1][other]
            and (b[0][axis] > 0 if sign > 0 else b[1][axis] < 0)]
    if check(hits, f"tray has a wall on the {d} side"):
        inner = min(b[0][axis] for b in hits) if sign > 0 else max(b[1][axis] for b in hits)
        walls[d] = (abs(inner), min(b[1][2] for b in hits))
if len(walls) == 4:
    fl = below[0]
    h = min(w[1] for w in walls.values())
    inner_x, inner_y = walls["+x"][0] + walls["-x"][0], walls["+y"][0] + walls["-y"][0]
    tilt = np.degrees(np.arctan2(np.sqrt(BALL_R ** 2 - (BALL_R - h) ** 2), BALL_R - h)) if h < BALL_R else 90.0
    print("  spoon tray (bowl frame, z = up normal):")
    print(f"    outer {fl[1][0]-fl[0][0]:.3f} x {fl[1][1]-fl[0][1]:.3f} m, inner {inner_x:.3f} x {inner_y:.3f} m, "
          f"wall height above floor {h:.3f} m, floor thickness {-fl[0][2]:.3f} m")
    print(f"    ball r={BALL_R}: side clearance {min(w[0] for w in walls.values()) - BALL_R:.4f} m; "
          f"static tilt needed to roll it over a wall ~{tilt:.1f} deg")
    check(min(w[0] for w in walls.values()) > BALL_R and h > 0.005, "a ball of radius 0.02 fits in the tray, walls > 5 mm")
T_s_f = fk_urdf(np.zeros(7), "panda_link8")
b_in_f = np.linalg.inv(T_s_f) @ T_s_b
print(f"    bowl centre in the flange (panda_link8) frame: {rl(b_in_f[:3, 3], 5)} "
      f"(radial {np.linalg.norm(b_in_f[:2, 3]):.4f} m from the flange axis); up normal there {rl(b_in_f[:3, 2], 6)}")


# ---------------------------------------------------------------- poses
def link_prims(q, names):
    out = []
    for n in names:
        T = fk_urdf(q, n)
        for g, xyz, rpy in links[n]["prims"]["collision"]:
            out.append((n, g, prim_pose(T, xyz, rpy)))
    return out


def report_pose(label, q, strict):
    Tb = fk_urdf(q, "spoon_bowl_center")
    up = Tb[:3, 2]
    tilt = np.degrees(2 * np.arcsin(min(1.0, np.linalg.norm(up - [0, 0, 1]) / 2)))
    print(f"  {label} q = {rl(q)}")
    print(f"    flange position {rl(fk_urdf(q, 'panda_link8')[:3, 3])}, flange z {rl(fk_urdf(q, 'panda_link8')[:3, 2], 6)}")
    print(f"    spoon_bowl_center position {rl(Tb[:3, 3])}")
    print(f"    tray up normal {rl(up, 9)}  (tilt from +z {tilt:.2e} deg)")
    ball_c = Tb[:3, 3] + BALL_R * up
    arm = link_prims(q, ARM + ["panda_link8"])
    spoon = link_prims(q, ["spoon"])
    d_ball = min((sdf(g, T, ball_c[None])[0] - BALL_R, n) for n, g, T in arm)
    d_ball_spoon = min(sdf(g, T, ball_c[None])[0] - BALL_R for _, g, T in spoon)
    d_spoon = min(((sdf(g, T, P).min(), n) for _, gs, Ts in spoon for P in [box_surface(gs, Ts)]
                   for n, g, T in arm if n != "panda_link8"), key=lambda t: t[0])
    print(f"    resting ball (r={BALL_R}) centre {rl(ball_c)}: gap to the spoon {d_ball_spoon:.2e} m "
          f"(0 = resting on the floor); nearest arm link {d_ball[1]} at {d_ball[0]:.4f} m")
    print(f"    spoon vs arm links 0..7: nearest {d_spoon[1]} at {d_spoon[0]:.4f} m (1 mm surface sampling)")
    if strict:
        check(abs(d_ball_spoon) < 1e-9, "ball rests on the tray floor without penetrating the walls")
        check(d_ball[0] > 0 and d_spoon[0] > 0, f"{label}: spoon and resting ball clear of the arm")
    return tilt


tilt = report_pose("typical pose", Q_TYP, strict=True)
check(tilt < 1.0, "tray within 1 deg of horizontal at the typical pose")
if tilt > 0.01:  # not exactly level: find q6 that levels it (1-D search, other joints fixed)
    f = lambda x: np.linalg.norm(fk_urdf(np.r_[Q_TYP[:5], x, Q_TYP[6]], "spoon_bowl_center")[:3, 2] - [0, 0, 1])
    grid = np.linspace(lo[5], hi[5], 3001)
    x = grid[np.argmin([f(g) for g in grid])]
    a, b = x - 0.002, x + 0.002
    for _ in range(60):
        m1, m2 = a + (b - a) / 3, b - (b - a) / 3
        a, b = (a, m2) if f(m1) < f(m2) else (m1, b)
    report_pose("levelled (q6 adjusted)", np.r_[Q_TYP[:5], (a + b) / 2, Q_TYP[6]], strict=False)
report_pose("Franka home pose", Q_HOME, strict=False)

print()
if failures:
    print(f"{len(failures)} check(s) FAILED")
    sys.exit(1)
print("ALL CHECKS PASSED")
