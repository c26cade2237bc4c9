"""Slow, obviously correct twins of swarmvec's kernels (plain Python / NumPy, no Numba).

Each twin restates its thesis equation directly, or computes the same quantity another
way (geometry by projection instead of by the quadratic formula, polygons instead of
clamping), so a kernel and its twin agreeing on random inputs is real evidence.
The random-number twins use Python's unbounded integers, masked to 64 bits.
"""

from __future__ import annotations

import math

import numpy as np

# ---------------------------------------------------------------------------- angles


def wrap(a: float) -> float:
    """Angle in [-pi, pi)."""
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


def angle_diff(a: float, b: float) -> float:
    """Smallest |a - b| on the circle (for comparing angles)."""
    return abs(math.atan2(math.sin(a - b), math.cos(a - b)))


# ---------------------------------------------------------------------------- rng

_M64 = (1 << 64) - 1
_GOLDEN = 0x9E3779B97F4A7C15


def mix64(z: int) -> int:
    """SplitMix64's finaliser on Python ints."""
    z &= _M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
    return z ^ (z >> 31)


def robot_key(trial_seed: int, robot: int) -> int:
    return mix64(int(trial_seed) ^ mix64((robot * _GOLDEN + 0x5EED) & _M64))


def draw_u64(key: int, step: int, stream: int, k: int) -> int:
    counter = (step << 32) | (stream << 24) | k
    return mix64((int(key) + counter * _GOLDEN) & _M64)


def uniform(key: int, step: int, stream: int, k: int) -> float:
    """U[0, 1): the top 53 bits of the draw over 2**53."""
    return (draw_u64(key, step, stream, k) >> 11) / 2.0**53


def normal(key: int, step: int, stream: int, k: int) -> float:
    """Box-Muller from the two 32-bit halves of one draw."""
    return normal_pair(key, step, stream, k)[0]


def normal_pair(key: int, step: int, stream: int, k: int) -> tuple:
    """Both Box-Muller outputs of one draw."""
    x = draw_u64(key, step, stream, k)
    u1 = ((x >> 32) + 0.5) / 2.0**32
    u2 = (x & 0xFFFFFFFF) / 2.0**32
    r = math.sqrt(-2.0 * math.log(u1))
    return r * math.cos(2.0 * math.pi * u2), r * math.sin(2.0 * math.pi * u2)


# ---------------------------------------------------------------------------- motors, body


def sign(w: float) -> float:
    return 0.0 if w == 0.0 else math.copysign(1.0, w)


def output_torque(volt_v, shaft_w, c_t, c_e, r_ohm, c_c, c_v, gear):
    """Thesis eq. 2.2, term by term."""
    tau_g = c_t / r_ohm * volt_v - c_e * c_t / r_ohm * shaft_w  # 2.2a
    tau = tau_g - c_c * sign(shaft_w) - c_v * shaft_w  # 2.2b
    return gear * tau  # 2.2c


def advance_velocity(
    speed,
    yaw_rate,
    u_l,
    u_r,
    dt,
    mass,
    inertia,
    lin_damp,
    rot_damp,
    half_base,
    wheel_r,
    c_t,
    c_e,
    r_ohm,
    c_c,
    c_v,
    gear,
):
    """Eq. 2.3 (inverted for the wheels), 2.2 at each wheel, 2.5 with A = 1/r_w,
    B = R/r_w, and one Euler step, eq. 2.6a-b."""
    # eq. 2.3: V = (v_L + v_R)/2, omega = -(v_L - v_R)/(2R)  =>  v_L,R = V -+ R omega
    v_l = speed - half_base * yaw_rate
    v_r = speed + half_base * yaw_rate
    # each motor turns G times faster than its wheel: shaft speed = G v / r_w
    tau_l = output_torque(u_l, gear * v_l / wheel_r, c_t, c_e, r_ohm, c_c, c_v, gear)
    tau_r = output_torque(u_r, gear * v_r / wheel_r, c_t, c_e, r_ohm, c_c, c_v, gear)
    a_coef = 1.0 / wheel_r
    b_coef = half_base / wheel_r
    v_dot = (a_coef * (tau_l + tau_r) - lin_damp * speed) / mass  # 2.5a
    phi_ddot = (b_coef * (-tau_l + tau_r) - rot_damp * yaw_rate) / inertia  # 2.5b
    return speed + v_dot * dt, yaw_rate + phi_ddot * dt  # 2.6a, b


def wheel_speeds(speed, yaw_rate, half_base):
    return speed - half_base * yaw_rate, speed + half_base * yaw_rate


def voltages(forward, turn, volt_max):
    clip = lambda u: min(1.0, max(-1.0, u))  # noqa: E731
    return clip(forward - turn) * volt_max, clip(forward + turn) * volt_max


# ---------------------------------------------------------------------------- contacts


def contact_target(gap, dt, slop, beta):
    """The relative normal velocity a contact must reach: the gap closed and no more
    (speculative), or the overlap beyond slop removed at rate beta."""
    return -gap / dt if gap >= 0 else beta * max(-gap - slop, 0.0) / dt


def contact_list(p, v, rad, inv_m, rest, n_bodies, width, height, wall_e, dt, slop, beta, v_bounce):
    """Every contact of bodies 0..n-1 (the last the prey) as dicts, in the solve's order:
    body a's pairs with higher bodies (the prey last), then a's walls; the prey's walls."""
    out = []
    travel = 2.0 * max(float(np.linalg.norm(u)) for u in v) * dt
    for a in range(n_bodies):
        for b in range(a + 1, n_bodies):
            d = p[b] - p[a]
            dist = float(np.linalg.norm(d))
            gap = dist - rad[a] - rad[b]
            if dist == 0.0 or gap >= 0.05 * (rad[a] + rad[b]) + travel:
                continue
            n = d / dist
            # an impact: overlapping at the predicted positions, approaching along their normal
            q = (p[b] + v[b] * dt) - (p[a] + v[a] * dt)
            qn = float(np.linalg.norm(q))
            impact = 0 < qn < rad[a] + rad[b] and float((v[b] - v[a]) @ (q / qn)) < -v_bounce
            out.append(
                dict(
                    a=a,
                    b=b,
                    n=n,
                    k=1.0 / (inv_m[a] + inv_m[b]),
                    want=contact_target(gap, dt, slop, beta),
                    e=min(rest[a], rest[b]) if impact else 0.0,
                    n_impact=q / qn if impact else None,
                )
            )
        for axis, size in ((0, width), (1, height)):
            low = p[a][axis] < size / 2
            gap = p[a][axis] - rad[a] if low else size - p[a][axis] - rad[a]
            if gap >= 0.05 * rad[a] + 0.5 * travel:
                continue
            n = np.zeros(2)
            n[axis] = -1.0 if low else 1.0  # out of the arena
            vn0 = float(-v[a] @ n)
            impact = vn0 < -v_bounce and gap + vn0 * dt < 0
            out.append(
                dict(
                    a=a,
                    b=None,
                    n=n,
                    k=1.0 / inv_m[a],
                    want=contact_target(gap, dt, slop, beta),
                    e=min(rest[a], wall_e) if impact else 0.0,
                    n_impact=n,
                )
            )
    return out


def solve(
    px,
    py,
    vx,
    vy,
    rad,
    inv_m,
    rest,
    n_bodies,
    width,
    height,
    wall_e,
    iters,
    dt,
    friction_budget,
    slop,
    beta,
    v_bounce,
    hx,
    hy,
    grip_budget,
):
    """Eq. 2.8 once for each impact, in order; then projected Gauss-Seidel on the
    contacts' normal velocities, each pass followed by each robot's sideways wheel grip
    (an impulse across its heading (hx, hy) capped at grip_budget in total, for robots
    touching something or sliding) and by the prey's floor friction as an impulse capped
    at friction_budget in total (eq. 2.7 when nothing touches it).
    Returns (vx, vy, passes) as new arrays."""
    p = np.stack([px, py], axis=1).astype(float)
    v = np.stack([vx, vy], axis=1).astype(float)
    cs = contact_list(p, v, rad, inv_m, rest, n_bodies, width, height, wall_e, dt, slop, beta, v_bounce)
    for c in cs:
        if c["e"] > 0:
            n = c["n_impact"]
            vb = v[c["b"]] if c["b"] is not None else np.zeros(2)
            vn = float((vb - v[c["a"]]) @ n)
            if vn < 0:
                j = -(1 + c["e"]) * vn * c["k"]  # 2.8a
                v[c["a"]] = v[c["a"]] - j * n * inv_m[c["a"]]  # 2.8b
                if c["b"] is not None:
                    v[c["b"]] = v[c["b"]] + j * n * inv_m[c["b"]]  # 2.8c
    total = [0.0] * len(cs)
    friction = np.zeros(2)
    prey = n_bodies - 1
    side = [np.array([-hy[i], hx[i]]) for i in range(prey)]  # each robot's left
    gripped = {i for i in range(prey) if float(v[i] @ side[i]) != 0.0}
    gripped |= {c["a"] for c in cs if c["a"] < prey}
    gripped |= {c["b"] for c in cs if c["b"] is not None and c["b"] < prey}
    grip = [0.0] * prey
    passes = 0
    for _ in range(iters):
        passes += 1
        changed = False
        for i, c in enumerate(cs):
            vb = v[c["b"]] if c["b"] is not None else np.zeros(2)
            vn = float((vb - v[c["a"]]) @ c["n"])
            new = max(total[i] + (c["want"] - vn) * c["k"], 0.0)
            j = new - total[i]
            if j != 0.0:
                changed |= (
                    abs(j) * (inv_m[c["a"]] + (inv_m[c["b"]] if c["b"] is not None else 0)) > 1e-9
                )  # contacts.SETTLED: the relative velocity changed
                total[i] = new
                v[c["a"]] = v[c["a"]] - j * c["n"] * inv_m[c["a"]]
                if c["b"] is not None:
                    v[c["b"]] = v[c["b"]] + j * c["n"] * inv_m[c["b"]]
        if grip_budget > 0:
            for i in sorted(gripped):
                new = min(max(grip[i] - float(v[i] @ side[i]) / inv_m[i], -grip_budget), grip_budget)
                j = new - grip[i]
                if j != 0.0:
                    grip[i] = new
                    v[i] = v[i] + j * side[i] * inv_m[i]
                    changed |= abs(j) * inv_m[i] > 1e-9
        if friction_budget > 0 and inv_m[prey] > 0:
            want = friction - (1.0 / inv_m[prey]) * v[prey]  # the impulse that stops the prey
            size = math.sqrt(want[0] ** 2 + want[1] ** 2)
            if size > friction_budget:  # sliding: the whole budget against the motion
                want = want * (friction_budget / size)
                new_v = v[prey] + (want - friction) * inv_m[prey]
            else:  # held: at rest
                new_v = np.zeros(2)
            changed |= float(np.max(np.abs(new_v - v[prey]))) > 1e-9
            v[prey] = new_v
            friction = want
        if not changed:
            break
    return v[:, 0].copy(), v[:, 1].copy(), passes


def floor_friction(vx, vy, mu, grav, dt):
    """Eq. 2.7: the speed drops by mu g dt per step (Delta V_N = g dt), never below 0."""
    speed = math.hypot(vx, vy)
    if speed == 0.0:
        return 0.0, 0.0
    new_speed = max(speed - mu * grav * dt, 0.0)
    return vx * new_speed / speed, vy * new_speed / speed


# ---------------------------------------------------------------------------- rays


def ray_circle(o, d, c, r):
    """Distance along the unit ray (o, d) to circle (c, r) by projecting the centre on
    the ray; 0 when o is inside or on the circle, inf when the ray misses."""
    o, d, c = (np.asarray(v, dtype=float) for v in (o, d, c))
    oc = c - o
    if float(np.dot(oc, oc)) <= r * r:
        return 0.0
    t_closest = float(np.dot(oc, d))  # foot of the centre on the ray's line
    h2 = float(np.dot(oc, oc)) - t_closest**2
    if h2 > r * r or t_closest < 0.0:
        return math.inf
    return t_closest - math.sqrt(max(r * r - h2, 0.0))


def ray_box(o, d, width, height):
    """Distance from a point inside [0, W] x [0, H] along unit d to the first wall line it
    meets (each of the four lines intersected separately)."""
    best = math.inf
    for axis, wall in ((0, 0.0), (0, width), (1, 0.0), (1, height)):
        if d[axis] == 0.0:
            continue
        t = (wall - o[axis]) / d[axis]
        if t >= 0.0:
            best = min(best, t)
    return best


def proximity(dist, range_m):
    return 0.0 if dist >= range_m else 1.0 - dist / range_m


def ray_angles(centre, n_rays, opening):
    if n_rays == 1:
        return [centre]
    return [centre - opening / 2 + opening * k / (n_rays - 1) for k in range(n_rays)]


def ir_distance(
    i,
    sensor_angle,
    n_rays,
    opening,
    x,
    y,
    phi,
    n_robots,
    robot_r,
    prey_x,
    prey_y,
    prey_r,
    width,
    height,
    range_m,
):
    """Nearest hit over the sensor's rays, from its mount on robot i's rim; every body is
    tested (no culling)."""
    a0 = phi[i] + sensor_angle
    s = np.array([x[i] + robot_r * math.cos(a0), y[i] + robot_r * math.sin(a0)])
    best = math.inf
    for a in ray_angles(a0, n_rays, opening):
        d = np.array([math.cos(a), math.sin(a)])
        hits = [ray_box(s, d, width, height), ray_circle(s, d, (prey_x, prey_y), prey_r)]
        hits += [ray_circle(s, d, (x[j], y[j]), robot_r) for j in range(n_robots) if j != i]
        best = min(best, min(hits))
    return best


# ---------------------------------------------------------------------------- bumpers


def _segment_distance(p, a, b):
    ab = b - a
    t = min(max(float(np.dot(p - a, ab) / np.dot(ab, ab)), 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def square_corners(centre, u, half):
    """Corners (counter-clockwise) of the square with centre, unit axis u, half side."""
    v = np.array([-u[1], u[0]])
    return [centre + half * (su * u + sv * v) for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]


def polygon_circle_overlap(corners, c, r):
    """Convex polygon vs circle: distance from the centre to the polygon (0 inside) < r."""
    c = np.asarray(c, dtype=float)

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    inside = all(cross(corners[(k + 1) % 4] - corners[k], c - corners[k]) >= 0 for k in range(4))
    if inside:
        return True
    return min(_segment_distance(c, corners[k], corners[(k + 1) % 4]) for k in range(4)) < r


def bumpers(i, n_bump, span, size, x, y, phi, n_robots, robot_r, prey_x, prey_y, prey_r, width, height):
    """Bitmask: bumper k is a size x size square just outside robot i's rim at heading
    + span * (2k/(n-1) - 1); it fires when it leaves the arena or overlaps a body."""
    mask = 0
    for k in range(n_bump):
        a = phi[i] + (span * (2.0 * k / (n_bump - 1) - 1.0) if n_bump > 1 else 0.0)
        u = np.array([math.cos(a), math.sin(a)])
        centre = np.array([x[i], y[i]]) + (robot_r + size / 2) * u
        corners = square_corners(centre, u, size / 2)
        hit = any(q[0] < 0 or q[0] > width or q[1] < 0 or q[1] > height for q in corners)
        hit = hit or polygon_circle_overlap(corners, (prey_x, prey_y), prey_r)
        hit = hit or any(
            polygon_circle_overlap(corners, (x[j], y[j]), robot_r) for j in range(n_robots) if j != i
        )
        if hit:
            mask |= 1 << k
    return mask


# ---------------------------------------------------------------------------- camera

# camera feature indices, as in swarmvec.camera (kept literal here on purpose)
CF = dict(
    prey_seen=0,
    prey_d=1,
    prey_b=2,
    nest_seen=3,
    nest_d=4,
    nest_b=5,
    lead_seen=6,
    lead_d=7,
    lead_b=8,
    white_near=9,
    assigned=10,
    recruiter=11,
    purple=12,
    occupied=13,
    prey_r=14,
)
N_CF = 15
LED_OFF, LED_WHITE, LED_PURPLE, LED_RECRUITER, LED_FLAGGED = 0, 1, 2, 3, 4
STREAM_CAM = 3


def look(
    i,
    key,
    step,
    x,
    y,
    phi,
    led,
    n_robots,
    prey_x,
    prey_y,
    prey_r,
    nest_x,
    nest_y,
    nest_r,
    cam_range,
    d_sigma,
    b_sigma,
    pair_dist,
    free_dist,
    free_angle,
    draw=normal_pair,
):
    """What robot i's camera sees (thesis 2.2.3): distances (to the prey's and nest's
    rims, to robots' centres) with multiplicative noise S N(1, d_sigma) (eq. 2.1),
    bearings with additive N(0, b_sigma); an object is seen when its noisy distance is
    within range. Noise: the normal pair k of (key, step, camera stream) gives an object's
    (distance, bearing) noise; k = 0 prey, 1 nest, 2 + j robot j.

    Two documented short cuts of the kernel are reproduced: the prey and nest are
    skipped when even a 4-sigma draw could not bring them into range, and robots
    farther than range (1 + 4 sigma) on either axis are skipped.
    """
    out = np.zeros(N_CF)
    me = np.array([x[i], y[i]])
    for obj, (cx, cy, cr), kd in (
        ("prey", (prey_x, prey_y, prey_r), 0),
        ("nest", (nest_x, nest_y, nest_r), 1),
    ):
        rel = np.array([cx, cy]) - me
        d_true = float(np.linalg.norm(rel)) - cr
        if d_true - 4 * d_sigma * abs(d_true) > cam_range:
            continue
        nd, nb = draw(key, step, STREAM_CAM, kd)
        d = d_true * (1 + d_sigma * nd)
        if d <= cam_range:
            out[CF[obj + "_seen"]] = 1.0
            out[CF[obj + "_d"]] = max(d, 0.0)
            out[CF[obj + "_b"]] = wrap(math.atan2(rel[1], rel[0]) - phi[i] + b_sigma * nb)
            if obj == "prey":  # the centre's distance less the rim's: the radius
                out[CF["prey_r"]] = cr
    seen = []  # (noisy distance, bearing, colour) of robots in view
    reach = cam_range * (1 + 4 * d_sigma)
    for j in range(n_robots):
        if j == i or led[j] == LED_OFF:
            continue
        rel = np.array([x[j], y[j]]) - me
        if abs(rel[0]) > reach or abs(rel[1]) > reach:
            continue
        nd, nb = draw(key, step, STREAM_CAM, 2 + j)
        d = float(np.linalg.norm(rel)) * (1 + d_sigma * nd)
        if d > cam_range:
            continue
        b = wrap(math.atan2(rel[1], rel[0]) - phi[i] + b_sigma * nb)
        seen.append((d, b, int(led[j])))
    leaders = [s for s in seen if s[2] in (LED_WHITE, LED_RECRUITER, LED_FLAGGED)]
    if leaders:
        d, b, _ = min(leaders, key=lambda s: s[0])  # the nearest; the first of ties
        out[CF["lead_seen"]], out[CF["lead_d"]], out[CF["lead_b"]] = 1.0, d, b
    out[CF["white_near"]] = float(any(c == LED_WHITE and d < pair_dist for d, _, c in seen))
    out[CF["assigned"]] = float(any(c in (LED_RECRUITER, LED_FLAGGED) for _, _, c in seen))
    out[CF["recruiter"]] = float(any(c == LED_RECRUITER for _, _, c in seen))
    out[CF["purple"]] = float(any(c == LED_PURPLE for _, _, c in seen))
    if out[CF["prey_seen"]]:
        out[CF["occupied"]] = float(
            any(d < free_dist and angle_diff(b, out[CF["prey_b"]]) < free_angle for d, b, _ in seen)
        )
    return out


# ---------------------------------------------------------------------------- odometry, FSM


def odometry(x_est, y_est, phi_est, v_l, v_r, half_base, dt, noise_l, noise_r, sigma):
    """Encoders read each wheel's speed with multiplicative slip noise N(1, sigma) (eq. 2.1);
    eq. 2.3 gives V and omega; Euler as eq. 2.6 (position with the old heading)."""
    m_l = v_l * (1 + sigma * noise_l)
    m_r = v_r * (1 + sigma * noise_r)
    v = (m_l + m_r) / 2
    omega = -(m_l - m_r) / (2 * half_base)
    return (x_est + v * math.cos(phi_est) * dt, y_est + v * math.sin(phi_est) * dt, phi_est + omega * dt)


def transition(state, ev, table):
    """Subsumption over a dense (n_states, n_events) table: scan events from the highest
    priority (bit 0) down; the first active one that the state's row handles decides."""
    active = [k for k in range(table.shape[1]) if ev & (1 << k)]
    for k in active:
        if table[state, k] >= 0:
            return int(table[state, k])
    return int(state)


def transition_ordered(state, ev, trans_event, trans_next):
    """Subsumption over a state's own ordered list: the set of its listed events that are
    active, and of those the one listed first."""
    listed = [(j, int(e)) for j, e in enumerate(trans_event[state]) if e >= 0]
    hits = [j for j, e in listed if ev & (1 << e)]
    return int(trans_next[state, min(hits)]) if hits else int(state)


def dense(trans_event, trans_next, n_events):
    """The ordered lists as a dense table (for strategies whose lists follow the event
    order, the two give the same transitions)."""
    n = trans_event.shape[0]
    table = np.full((n, n_events), -1, dtype=np.int16)
    for s in range(n):
        for e, t in zip(trans_event[s], trans_next[s]):
            if e >= 0:
                table[s, e] = t
    return table


def alpha(prey_bearing, x_est, y_est, phi_est, nest_x, nest_y):
    """Signed angle from the estimated direction to the nest to the direction of the
    prey (Fig. 3.3a), from the vectors' cross and dot products."""
    u = np.array([math.cos(phi_est + prey_bearing), math.sin(phi_est + prey_bearing)])
    w = np.array([nest_x - x_est, nest_y - y_est])
    return math.atan2(w[0] * u[1] - w[1] * u[0], float(np.dot(w, u)))
