"""The independent reference of the cross-check: a World (xcheck_world.py) built and run in
pymunk (Chipmunk2D, the engine behind ARGoS's dynamics2d).

The world, as swarmvec models it, in Chipmunk's terms (constants read from the config
itself, not from swarmvec's phys vector):
  * robots and the prey are discs with conf/'s masses, radii and restitutions; contacts
    are frictionless (shape friction 0), as swarmvec's are, with restitution
    min(e_a, e_b) (eq. 2.8; Chipmunk's own rule would be the product) set per contact;
  * the arena's walls are static segments (extended past the corners so that a disc in a
    corner meets two flat walls, not a segment's end cap); a scenario's obstacles are static
    segments (a box: its four sides) and static circles, with the walls' restitution;
  * the prey's Coulomb floor friction is the standard top-down construction: a PivotJoint
    to the static body with max_bias = 0 (a pure velocity constraint: it never pulls the
    prey back) and max_force = mu m g, so the solver applies at most mu m g dt of friction
    impulse per step, shared with the contacts in one solve; rotation likewise through a
    GearJoint with max_bias = 0 and the torque (2/3) mu m g R of a disc pressing evenly on
    the floor (a disc prey is never spun by frictionless contacts); a polygon prey
    (prey.shape=polygon) is a Poly of pymunk's own moment of inertia (moment_for_poly) and
    its gear's max torque mu m g r_eff (shapes.mean_radius: its footprint's mean distance
    from the centroid);
  * robots are driven by swarmvec's motor model: every step, in the body's velocity update,
    eq. 2.2 at each wheel and eq. 2.5 (tests/naive.py's twin) advance the forward speed
    (velocity . heading) and the yaw rate by one Euler step, i.e. the drive impulse F(v) dt
    along the heading. Sideways (robot.sideways): with `skid` (the thesis's model) the
    velocity update keeps only the velocity along the heading (what swarmvec does at the
    end of its step: speed = v . heading); with `grip` it keeps the sideways velocity, and
    the wheels' sideways grip is a GrooveJoint to the static body along the robot's heading
    this step, max_bias = 0 and max_force = mu_w m g: at most mu_w m g dt of sideways
    impulse per step, shared with the contacts in one solve (swarmvec: contacts.py).
    Rotation is the motors' alone (infinite moment of inertia: a frictionless contact
    cannot turn a disc);
  * the same dt; ITERATIONS solver iterations (Chipmunk's default is 10), enough for
    a converged reference (experiments/crosscheck.py reruns every scenario at
    4 x ITERATIONS and prints the largest change); collision slop SLOP_M.

Time stepping: Chipmunk integrates positions at the start of a step, from the velocity the
previous step solved (plus its position-correction "bias" velocity), then detects contacts
there and solves; swarmvec solves at candidate positions x + v dt first and then moves.
Started from the same state, Chipmunk therefore detects a contact at the same positions as
swarmvec's candidates, and its position after step k + 1 is swarmvec's x_k plus the first
step's v_0 dt (Chipmunk moves the bodies by their initial velocity before any solve).
Positions are reported in swarmvec's convention: read after step k + 1, less v_0 dt.
"""

from __future__ import annotations

import math

import naive
import numpy as np
import pymunk
from xcheck_world import Trajectory, World

from swarmvec import shapes

ITERATIONS = 100
SLOP_M = 1e-4  # penetration Chipmunk leaves uncorrected (its default 0.1 is for pixels)


def run(world: World, iterations: int = ITERATIONS) -> Trajectory:
    """The world stepped `world.steps` times in a pymunk Space."""
    cfg = world.cfg
    rc, pc, mc = cfg["robot"], cfg["prey"], cfg["robot"]["motor"]
    w, h = float(cfg["arena"]["width_m"]), float(cfg["arena"]["height_m"])
    dt, grav = world.dt, float(cfg["sim"]["gravity_mps2"])
    m_r, rr = float(rc["mass_kg"]), float(rc["radius_m"])
    m_p, pr, mu = float(cfg["prey_mass"]), float(pc["radius_m"]), float(pc["friction_coeff"])
    motor = (
        float(rc["inertia_kgm2"]),
        float(rc["lin_damping_nspm"]),
        float(rc["rot_damping_nms"]),
        rr,
        float(rc["wheel_radius_m"]),
        float(mc["torque_const_nmpa"]),
        float(mc["emf_const_vspr"]),
        float(mc["resistance_ohm"]),
        float(mc["coulomb_nm"]),
        float(mc["viscous_nmspr"]),
        float(mc["gear_ratio"]),
    )

    space = pymunk.Space()
    space.iterations = iterations
    space.collision_slop = SLOP_M
    space.gravity = (0.0, 0.0)  # top-down: gravity acts through the floor friction
    space.damping = 1.0

    def restitution(arb, _space, _data):
        a, b = arb.shapes
        arb.restitution = min(a.elasticity, b.elasticity)  # eq. 2.8: the smaller one

    space.on_collision(None, None, pre_solve=restitution)

    e_wall = float(cfg["arena"]["wall_restitution"])
    ext = 1.0
    for a, b in (
        ((-ext, 0.0), (w + ext, 0.0)),
        ((w, -ext), (w, h + ext)),
        ((w + ext, h), (-ext, h)),
        ((0.0, h + ext), (0.0, -ext)),
    ):
        seg = pymunk.Segment(space.static_body, a, b, 0.0)
        seg.elasticity, seg.friction = e_wall, 0.0
        space.add(seg)

    _obstacles(space, cfg, e_wall)

    if shapes.kind(cfg) == "polygon":
        verts = [tuple(map(float, v)) for v in shapes.vertices(cfg)]
        prey = pymunk.Body(m_p, pymunk.moment_for_poly(m_p, verts))
        prey_shape = pymunk.Poly(prey, verts)
        r_eff = shapes.mean_radius(np.array(verts))
    else:
        prey = pymunk.Body(m_p, 0.5 * m_p * pr * pr)
        prey_shape = pymunk.Circle(prey, pr)
        r_eff = 2.0 / 3.0 * pr
    prey.position = world.prey[:2]
    prey.velocity = world.prey[2:]
    prey.angle, prey.angular_velocity = world.prey_spin
    prey_shape.elasticity, prey_shape.friction = float(pc["restitution"]), 0.0
    slide = pymunk.PivotJoint(space.static_body, prey, (0.0, 0.0), (0.0, 0.0))
    spin = pymunk.GearJoint(space.static_body, prey, 0.0, 1.0)
    slide.max_bias, slide.max_force = 0.0, mu * m_p * grav
    spin.max_bias, spin.max_force = 0.0, mu * m_p * grav * r_eff
    space.add(prey, prey_shape, slide, spin)
    prey_dv = np.array(world.prey_force, float) / m_p * dt
    turn0 = world.prey_spin[1] * dt  # Chipmunk's extra first turn (see below)

    def prey_velocity(body, _gravity, _damping, _dt):
        # the external torque at swarmvec's orientation of this step
        tau = world.torque_at(body.angle - turn0)
        body.angular_velocity = body.angular_velocity + tau / body.moment * dt
        body.velocity = (body.velocity.x + prey_dv[0], body.velocity.y + prey_dv[1])

    prey.velocity_func = prey_velocity

    bodies, grooves = [], []
    gripped = str(rc["sideways"]) == "grip"
    grip = float(rc["wheel_grip_coeff"]) * m_r * grav if gripped else 0.0
    for r in world.robots:
        body = pymunk.Body(m_r, math.inf)
        body.position = (r.x, r.y)
        body.angle = r.phi
        body.velocity = (r.speed * math.cos(r.phi), r.speed * math.sin(r.phi))
        shape = pymunk.Circle(body, rr)
        shape.elasticity, shape.friction = float(rc["restitution"]), 0.0
        body.velocity_func = _drive(r, m_r, dt, motor, keep_sideways=gripped)
        space.add(body, shape)
        bodies.append(body)
        if grip > 0.0:
            groove = pymunk.GrooveJoint(space.static_body, body, (0.0, 0.0), (1.0, 0.0), (0.0, 0.0))
            groove.max_bias, groove.max_force = 0.0, grip
            space.add(groove)
            grooves.append((groove, body))

    def align_grooves():
        """Each robot's groove along the heading it will have while this step solves
        (Chipmunk turns the body by its angular velocity first), through where it will be."""
        for groove, body in grooves:
            a = body.angle + body.angular_velocity * dt
            p = np.array(body.position) + np.array(body.velocity) * dt
            d = np.array([math.cos(a), math.sin(a)])
            groove.groove_a, groove.groove_b = tuple(p - 100.0 * d), tuple(p + 100.0 * d)

    tr = Trajectory.empty(world)
    tr.prey_pos[0], tr.prey_vel[0] = world.prey[:2], world.prey[2:]
    tr.prey_angle[0], tr.prey_omega[0] = world.prey_spin
    for i, r in enumerate(world.robots):
        tr.rob_pos[0, i] = r.x, r.y
        tr.rob_vel[0, i] = bodies[i].velocity
        tr.rob_speed[0, i], tr.rob_phi[0, i] = r.speed, r.phi
    first = [np.array(b.velocity) * dt for b in [*bodies, prey]]  # Chipmunk's extra v_0 dt
    for k in range(1, world.steps + 2):
        align_grooves()
        space.step(dt)
        if k >= 2:  # where step k - 1's velocity moved the bodies
            tr.prey_pos[k - 1] = np.array(prey.position) - first[-1]
            tr.prey_angle[k - 1] = prey.angle - turn0
            for i, b in enumerate(bodies):
                tr.rob_pos[k - 1, i] = np.array(b.position) - first[i]
        if k <= world.steps:
            tr.prey_vel[k] = prey.velocity
            tr.prey_omega[k] = prey.angular_velocity
            for i, b in enumerate(bodies):
                tr.rob_vel[k, i] = b.velocity
                # b.angle is the heading this step drove along; swarmvec turns after moving
                tr.rob_speed[k, i] = b.velocity.x * math.cos(b.angle) + b.velocity.y * math.sin(b.angle)
                tr.rob_phi[k, i] = b.angle + b.angular_velocity * dt
    return tr


def _obstacles(space, cfg: dict, e_wall: float) -> None:
    """The scenario's static obstacles (cfg["scenario"]): segments and the four sides of each
    box as static Segments of radius 0, pillars as static Circles; frictionless, with the
    walls' restitution (contacts take min(e, e_body), as swarmvec's)."""
    sc = cfg.get("scenario") or {}
    segs = [tuple(s) for s in sc.get("segments") or []]
    for x0, y0, x1, y1 in sc.get("boxes") or []:
        segs += [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    shapes = [pymunk.Segment(space.static_body, (x0, y0), (x1, y1), 0.0) for x0, y0, x1, y1 in segs]
    shapes += [pymunk.Circle(space.static_body, r, offset=(x, y)) for x, y, r in sc.get("discs") or []]
    for sh in shapes:
        sh.elasticity, sh.friction = e_wall, 0.0
        space.add(sh)


def _drive(robot, mass, dt, motor, keep_sideways: bool):
    """The robot's velocity update: eq. 2.2 + 2.5 (one Euler step) along its heading; the
    sideways velocity is dropped (skid) or left to the groove joint (grip)."""
    inertia, lin_damp, rot_damp, half_base, wheel_r, c_t, c_e, r_ohm, c_c, c_v, gear = motor
    u_l, u_r = robot.volt
    push_dv = robot.push / mass * dt

    def update(body, _gravity, _damping, _dt):
        c, s = math.cos(body.angle), math.sin(body.angle)
        forward = body.velocity.x * c + body.velocity.y * s + push_dv
        side = -body.velocity.x * s + body.velocity.y * c if keep_sideways else 0.0
        forward, body.angular_velocity = naive.advance_velocity(
            forward,
            body.angular_velocity,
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
        )
        body.velocity = (forward * c - side * s, forward * s + side * c)

    return update
