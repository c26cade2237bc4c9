"""The thesis controller (chapter 3): tables, events, transitions, scenarios."""

import numpy as np
import pytest
import thesis_states as TS

from swarmvec import batch, config, engine
from swarmvec import camera as C
from swarmvec import fsm as F
from swarmvec import params as P
from swarmvec import vocabulary as V
from swarmvec.camera import LED_FLAGGED, LED_OFF, LED_PURPLE, LED_RECRUITER, LED_WHITE
from swarmvec.errors import ConfigError

RECRUIT_STATES = {TS.S_WAIT, TS.S_RECRUIT_OUT, TS.S_RECRUIT_BACK, TS.S_PUSH_FLAGGED}


def cfg(*ov):
    c = config.compose_one(list(ov))
    return c


@pytest.fixture(scope="module")
def phys():
    return P.build_point(cfg())


# ---- tables -----------------------------------------------------------------------


def test_recruit_on_table_reaches_every_state():
    assert TS.THESIS.reachable() == set(range(TS.N_STATES))


def test_recruit_off_table_never_reaches_a_recruitment_state():
    reach = TS.THESIS_OFF.reachable()
    assert reach == set(range(TS.N_STATES)) - RECRUIT_STATES


def test_random_walk_table_is_walk_and_avoid_only():
    assert TS.RANDOM_WALK.reachable() == {0, 1} and TS.RANDOM_WALK.names == ("walk", "avoid")


def test_leds_follow_the_thesis_colours():
    st = TS.THESIS
    assert st.led[TS.S_WALK, 0] == LED_OFF
    assert st.led[TS.S_APPROACH, 0] == LED_WHITE and st.led[TS.S_PUSH, 0] == LED_WHITE
    assert st.led[TS.S_FOLLOW, 0] == LED_PURPLE
    assert st.led[TS.S_RECRUIT_OUT, 0] == LED_RECRUITER
    assert st.led[TS.S_PUSH_FLAGGED, 0] == LED_FLAGGED
    # the flag is sticky: a flagged robot shows it in every white state
    assert st.led[TS.S_CIRCLE, 1] == LED_FLAGGED and st.led[TS.S_WALK, 1] == LED_OFF


def test_unknown_strategy_is_rejected_by_name():
    with pytest.raises(ConfigError, match="strategy=telepathy: no such option; available: .*thesis"):
        cfg("strategy=telepathy")


# ---- events -----------------------------------------------------------------------


def _cam(**kw):
    c = np.zeros(C.N_CF)
    for k, v in kw.items():
        c[getattr(C, "CF_" + k.upper())] = v
    return c


def _events(
    phys,
    cam,
    ir=(0.0, 0.0),
    bump=0,
    flags=0,
    prey_lost=0,
    lead_lost=0,
    t_in=0,
    timeout=0,
    pose=(12.0, 8.0, np.pi),
):
    al = F.alpha(cam[C.CF_PREY_B], *pose, phys.arena.nest_x_m, phys.arena.nest_y_m)
    ev = F.events(
        cam,
        ir[0],
        ir[1],
        bump,
        flags,
        prey_lost,
        lead_lost,
        t_in,
        timeout,
        pose[0],
        pose[1],
        al,
        -1.0,
        -1,
        phys,
    )
    return {V.EVENT_NAMES[k] for k in range(V.N_EVENTS) if (ev >> k) & 1}


def behind_pose(phys, dist=1.25):
    """A pose right behind the prey on the nest line, facing the prey (alpha = 0)."""
    px, py, nx, ny = phys.prey.x_m, phys.prey.y_m, phys.arena.nest_x_m, phys.arena.nest_y_m
    u = np.array([px - nx, py - ny]) / np.hypot(px - nx, py - ny)
    x, y = px + dist * u[0], py + dist * u[1]
    return x, y, np.arctan2(-u[1], -u[0])


def test_prey_in_view_and_near(phys):
    far = _events(phys, _cam(prey_seen=1, prey_d=0.9, prey_b=0.0))
    near = _events(phys, _cam(prey_seen=1, prey_d=phys.robot.radius_m + 0.05, prey_b=0.0))
    assert "prey_seen" in far and "prey_near" not in far
    assert "prey_near" in near


def test_behind_and_free_only_when_alpha_small(phys):
    pose = behind_pose(phys)
    ev = _events(phys, _cam(prey_seen=1, prey_d=0.3, prey_b=0.0), pose=pose)
    assert "behind_free" in ev and "align_lost" not in ev
    side = _events(phys, _cam(prey_seen=1, prey_d=0.3, prey_b=np.radians(100)), pose=pose)
    assert "behind_free" not in side and "align_lost" in side
    taken = _events(phys, _cam(prey_seen=1, prey_d=0.3, prey_b=0.0, occupied=1), pose=pose)
    assert "behind_free" not in taken


def test_pairing_needs_a_wait_and_no_earlier_recruitment(phys):
    pose = behind_pose(phys)
    cam = _cam(prey_seen=1, prey_d=0.3, prey_b=0.0, white_near=1)
    wait_steps = int(phys.controller.recruitment.pair_min_wait_s / phys.sim.dt_s)
    assert "behind_pair" not in _events(phys, cam, t_in=wait_steps - 1, pose=pose)
    assert "behind_pair" in _events(phys, cam, t_in=wait_steps, pose=pose)
    assert "behind_pair" not in _events(phys, cam, t_in=wait_steps, flags=F.F_RECRUIT_DONE, pose=pose)


def test_lost_timeout_and_obstacle(phys):
    lost = int(np.ceil(phys.controller.transport.prey_lost_s / phys.sim.dt_s))
    assert "prey_lost" in _events(phys, _cam(), prey_lost=lost)
    assert "prey_lost" not in _events(phys, _cam(), prey_lost=lost - 1)
    assert "timeout" in _events(phys, _cam(), t_in=100, timeout=100)
    assert "timeout" not in _events(phys, _cam(), t_in=100, timeout=0)  # 0 = no timeout
    assert "obstacle" in _events(phys, _cam(), ir=(0.9, 0.0))
    assert "obstacle" in _events(phys, _cam(), bump=0b100)
    assert "obstacle" not in _events(phys, _cam(), ir=(0.1, 0.2))


# ---- transitions: (table, state, events) -> next state ---------------------------


def _mask(*names):
    return sum(1 << V.EVENT_NAMES.index(n) for n in names)


ON, OFF = TS.THESIS, TS.THESIS_OFF
CASES = [
    (ON, TS.S_WALK, ("prey_seen", "obstacle", "leader_seen"), TS.S_APPROACH),  # prey first
    (ON, TS.S_WALK, ("obstacle", "leader_seen"), TS.S_FOLLOW),
    (ON, TS.S_WALK, ("obstacle",), TS.S_AVOID),
    (ON, TS.S_AVOID, ("timeout",), TS.S_WALK),
    (ON, TS.S_FOLLOW, ("prey_seen",), TS.S_APPROACH),
    (ON, TS.S_FOLLOW, ("leader_lost",), TS.S_WALK),
    (ON, TS.S_APPROACH, ("prey_seen", "prey_near"), TS.S_CIRCLE),
    (ON, TS.S_APPROACH, ("prey_lost",), TS.S_WALK),
    (ON, TS.S_CIRCLE, ("prey_seen", "behind_free"), TS.S_WAIT),
    (OFF, TS.S_CIRCLE, ("prey_seen", "behind_free"), TS.S_PUSH),
    (ON, TS.S_CIRCLE, ("prey_seen", "behind_free", "behind_free_done"), TS.S_PUSH),
    (ON, TS.S_CIRCLE, ("prey_seen", "behind_free", "behind_assigned"), TS.S_PUSH),
    (ON, TS.S_CIRCLE, ("prey_seen", "behind_free", "see_recruiter"), TS.S_PUSH_FLAGGED),
    (OFF, TS.S_CIRCLE, ("prey_seen", "see_recruiter"), TS.S_CIRCLE),
    (ON, TS.S_WAIT, ("prey_seen", "behind_pair"), TS.S_RECRUIT_OUT),
    (ON, TS.S_WAIT, ("prey_seen", "see_recruiter", "behind_pair"), TS.S_PUSH_FLAGGED),
    (ON, TS.S_WAIT, ("timeout", "behind_pair"), TS.S_PUSH_FLAGGED),
    (ON, TS.S_RECRUIT_OUT, ("prey_lost", "prey_seen"), TS.S_RECRUIT_OUT),  # recruiter ignores the prey
    (ON, TS.S_RECRUIT_OUT, ("follower_seen",), TS.S_RECRUIT_BACK),
    (ON, TS.S_RECRUIT_OUT, ("at_nest",), TS.S_RECRUIT_BACK),
    (ON, TS.S_RECRUIT_BACK, ("prey_seen",), TS.S_APPROACH),
    (ON, TS.S_PUSH, ("prey_seen", "align_lost"), TS.S_CIRCLE),
    (ON, TS.S_PUSH, ("prey_lost", "align_lost"), TS.S_WALK),  # losing the prey wins
    (ON, TS.S_PUSH, ("prey_seen", "behind_free", "behind_pair"), TS.S_PUSH),
]


@pytest.mark.parametrize("table,state,evs,expected", CASES)
def test_transition(table, state, evs, expected):
    assert F.transition(state, _mask(*evs), table.trans_event, table.trans_next) == expected


def test_recruitment_states_mark_the_robot_done():
    st = TS.THESIS
    for s in (TS.S_RECRUIT_OUT, TS.S_PUSH, TS.S_PUSH_FLAGGED):
        assert st.enter_flags[s] & F.F_RECRUIT_DONE
    assert not st.enter_flags[TS.S_WAIT] & F.F_RECRUIT_DONE


# ---- scenarios on hand-built situations --------------------------------------------


def _one_robot(recruit, x, y, phi, state=TS.S_WALK):
    c = cfg("n_robots=1", f"recruit={recruit}", "sim.max_steps=20000")
    b = batch.make_batch([c], 1, 0, record_robots=True)
    st = b.state
    for arr, v in (
        (st.x, x),
        (st.y, y),
        (st.phi, phi),
        (st.x_est, x),
        (st.y_est, y),
        (st.phi_est, phi),
        (st.walk_heading, phi),
    ):
        arr[0, 0] = v
    st.fsm_state[0, 0] = state
    return b


def _states(b, upto):
    engine.advance(b.params, b.state, b.rec, b.point, b.seeds, upto)
    n = upto // int(b.params.point[0]["sim"]["record_every"])
    return b.rec.robot_state[0, :n, 0]


def test_robot_behind_the_prey_starts_pushing(phys):
    x, y, phi = behind_pose(phys, dist=1.5)
    b = _one_robot(False, x, y, phi)
    s = _states(b, 500)
    assert TS.S_PUSH in set(s)
    assert s[-1] == TS.S_PUSH


def test_robot_on_the_wrong_side_circles_round_to_the_back(phys):
    px, py, nx, ny = phys.prey.x_m, phys.prey.y_m, phys.arena.nest_x_m, phys.arena.nest_y_m
    u = np.array([px - nx, py - ny]) / np.hypot(px - nx, py - ny)
    x, y = px - 1.5 * u[0], py - 1.5 * u[1]  # between prey and nest
    b = _one_robot(False, x, y, np.arctan2(u[1], u[0]))  # facing the prey
    s = _states(b, 12000)
    first_circle = np.argmax(s == TS.S_CIRCLE)
    assert s[first_circle] == TS.S_CIRCLE
    assert TS.S_PUSH in set(s[first_circle:])
    # it got round: at the first push it is on the far side of the prey from the nest, within
    # the "behind" window of the far-side line (alpha read through the camera's bearing noise,
    # 4 sd of it, and 5 deg for alpha's nest direction taken from the robot, not the prey)
    k = first_circle + np.argmax(s[first_circle:] == TS.S_PUSH)
    rx, ry = b.rec.robot_x[0, k, 0], b.rec.robot_y[0, k, 0]
    off = np.degrees(np.arccos(((rx - px) * u[0] + (ry - py) * u[1]) / np.hypot(rx - px, ry - py)))
    p = b.params.point[0]
    window = np.degrees(p.controller.prepare.alpha_behind_rad + 4 * p.sensors.camera.bearing_noise_rad) + 5
    assert off < window < 90.0  # it started 180 deg round, between the prey and the nest


def test_robot_that_loses_the_prey_searches_again(phys):
    x, y, phi = behind_pose(phys, dist=1.25)
    b = _one_robot(False, x, y, phi)
    _states(b, 300)
    assert b.state.fsm_state[0, 0] in (TS.S_PUSH, TS.S_CIRCLE)
    b.state.prey_x[0], b.state.prey_y[0] = 3.0, 8.0  # the prey vanishes from view
    s = _states(b, 400)
    assert s[-1] in (TS.S_WALK, TS.S_AVOID)


def test_recruitment_happens_at_most_once_per_robot_and_never_without_it():
    c_on, c_off = cfg("recruit=on", "sim.max_steps=25000"), cfg("recruit=off", "sim.max_steps=25000")
    b = batch.make_batch([c_on, c_off], 6, 11, record_robots=True)
    batch.run(b)
    s = b.rec.robot_state
    entered = (s[:, 1:] == TS.S_RECRUIT_OUT) & (s[:, :-1] != TS.S_RECRUIT_OUT)
    on = b.point == 0
    assert entered[on].sum(axis=1).max() <= 1
    assert b.state.entries[on, TS.S_RECRUIT_OUT].sum() >= 1  # it does happen
    for st in RECRUIT_STATES:
        assert b.state.occupancy[~on, st].sum() == 0


@pytest.mark.slow
def test_thesis_setup_transports_the_light_prey_in_most_trials():
    b = batch.make_batch([cfg("prey_mass=3", "recruit=off")], 12, 5)
    batch.run(b)
    sim = b.params.point[0]["sim"]
    t = b.state.transport_step * sim["dt_s"]
    ok = (b.state.transport_step > 0) & (t <= sim["time_limit_s"])
    assert ok.sum() >= 10


def test_behaviour_gains_come_from_the_config():
    """The gains and speeds of the motor primitives are config values (conf/controller/):
    changing one changes the command by exactly that factor."""
    from swarmvec.behaviours import command

    cam = np.zeros(C.N_CF)
    cam[C.CF_PREY_SEEN], cam[C.CF_PREY_B], cam[C.CF_PREY_D] = 1.0, 0.1, 0.5
    for key, action, value, expect in [
        ("controller.avoid.turn", V.A_AVOID, 0.35, lambda fwd, turn: turn == 0.35 * -1),
        ("controller.approach.bearing_gain", V.A_APPROACH, 3.0, lambda fwd, turn: turn == 3.0 * 0.1),
        ("controller.recruitment.wait_face_gain", V.A_WAIT, 4.0, lambda fwd, turn: turn == 4.0 * 0.1),
    ]:
        p = P.build_point(cfg(f"{key}={value}"))
        fwd, turn = command(action, cam, 0.0, 0.0, 5.0, 5.0, 0.0, 0.0, -1, 1, 0.0, 0.0, 0.0, p)
        assert expect(fwd, turn), (key, fwd, turn)
    # backing off: below the proximity threshold the avoiding robot only turns
    p = P.build_point(cfg("controller.avoid.reverse_speed=0.3", "controller.avoid.reverse_proximity=0.6"))
    assert command(V.A_AVOID, cam, 0.7, 0.0, 5, 5, 0, 0, 1, 1, 0, 0, 0, p)[0] == -0.3
    assert command(V.A_AVOID, cam, 0.5, 0.0, 5, 5, 0, 0, 1, 1, 0, 0, 0, p)[0] == 0.0
