"""The controller's vocabulary: every event, motor primitive, LED colour and memory bit that
a strategy file (conf/strategy/*.yaml, docs/strategies.md) may name, with what it means.

This is the one place they are registered. A new event is a line in EVENTS, its constant
below (same order) and its test in fsm.events; a new motor primitive is a line in ACTIONS,
its constant and its branch in behaviours.command. tests/test_strategies.py checks that
the names and the constants agree.
"""

# LED colours (thesis 3.3); OFF robots are invisible to cameras. Here, not in camera.py, so
# that the config (strategies.py reads these) is read without importing Numba
LED_OFF, LED_WHITE, LED_PURPLE, LED_RECRUITER, LED_FLAGGED = 0, 1, 2, 3, 4
N_LED = 5

# events, by bit (fsm.events computes them every step); a state's transitions are tried in
# the order its strategy file lists them
EVENTS = (
    ("prey_lost", "the prey has been out of view for controller.transport.prey_lost_s"),
    ("timeout", "the state's own time limit (its `timeout`) has run out"),
    ("align_lost", "the prey is in view and |alpha| > controller.transport.alpha_realign_deg"),
    ("see_recruiter", "a robot showing the recruiter colour is in view"),
    (
        "behind_assigned",
        "behind the prey (|alpha| < controller.prepare.alpha_behind_deg), the spot "
        "is free and a recruiter or flagged robot is in view",
    ),
    (
        "behind_free_done",
        "behind the prey, the spot is free and this robot has recruited already (memory bit recruit_done)",
    ),
    (
        "behind_pair",
        "behind the prey, another white robot within controller.recruitment.pair_dist_m, "
        "this robot has not recruited and has waited recruitment.pair_min_wait_s",
    ),
    ("behind_free", "behind the prey and no robot occupies the spot (thesis Fig. 3.3b)"),
    ("follower_seen", "a robot showing the follower colour (purple) is in view"),
    (
        "at_nest",
        "the nest is in view within controller.recruitment.nest_reached_m, or odometry "
        "puts the robot that close to it",
    ),
    ("prey_near", "the prey is in view, rim to rim within controller.approach.near_m"),
    ("prey_seen", "the prey is in view"),
    ("leader_seen", "a robot that has found the prey (white, recruiter or flagged) is in view"),
    ("obstacle", "an IR reading above controller.avoid.ir_threshold, or a bumper pressed"),
    ("leader_lost", "no leader in view for controller.follow.lost_s"),
    (
        "goal_occluded",
        "the prey is in view and hides the goal (the nest beacon) from the camera: "
        "|alpha| below the prey's angular half-width less controller.occlusion.margin_deg",
    ),
    ("goal_visible", "the prey is in view and does not hide the goal (|alpha| above its half-width)"),
    (
        "stalled",
        "the robot's odometry has moved less than controller.stagnation.progress_m in the "
        "last controller.stagnation.stall_s (counted from entering the state)",
    ),
    ("stalled_alone", "stalled, and no other white robot within controller.recruitment.pair_dist_m"),
)
(
    EV_PREY_LOST,
    EV_TIMEOUT,
    EV_ALIGN_LOST,
    EV_SEE_RECRUITER,
    EV_BEHIND_ASSIGNED,
    EV_BEHIND_FREE_DONE,
    EV_BEHIND_PAIR,
    EV_BEHIND_FREE,
    EV_FOLLOWER_SEEN,
    EV_AT_NEST,
    EV_PREY_NEAR,
    EV_PREY_SEEN,
    EV_LEADER_SEEN,
    EV_OBSTACLE,
    EV_LEADER_LOST,
    EV_GOAL_OCCLUDED,
    EV_GOAL_VISIBLE,
    EV_STALLED,
    EV_STALLED_ALONE,
    N_EVENTS,
) = range(len(EVENTS) + 1)
EVENT_NAMES = tuple(name for name, _ in EVENTS)

# motor primitives (behaviours.command)
ACTIONS = (
    ("walk", "correlated random walk (thesis 3.3.1): steer to a heading redrawn at Poisson times"),
    ("avoid", "turn on the spot away from the side that sensed the obstacle; back off when very near"),
    ("approach", "head for the prey in view"),
    ("follow", "follow the leader in view, keeping controller.follow.min_dist_m"),
    ("circle", "circle the prey at controller.prepare.gap_m, the way chosen from alpha's sign"),
    ("wait", "hold the spot, facing the prey"),
    ("to_nest", "head for the nest by odometry, steering round what the IR senses"),
    ("to_prey", "head for the remembered prey position by odometry"),
    ("push", "face the prey and push (thesis 3.3.4)"),
    ("back_off", "reverse away from the prey in view at controller.stagnation.back_off_speed"),
)
(
    A_WALK,
    A_AVOID,
    A_APPROACH,
    A_FOLLOW,
    A_CIRCLE,
    A_WAIT,
    A_TO_NEST,
    A_TO_PREY,
    A_PUSH,
    A_BACK_OFF,
    N_ACTIONS,
) = range(len(ACTIONS) + 1)
ACTION_NAMES = tuple(name for name, _ in ACTIONS)
# the primitives that read the IR proximities (behaviours.command); they and EV_OBSTACLE (IR
# and bumpers) are all that read them, so a state with neither does not sense near
# obstacles (fsm.Tables.near)
IR_ACTIONS = (A_AVOID, A_TO_NEST, A_TO_PREY)
# the events that read what the camera sees of other robots beyond whether a leader is in
# view, and the primitives that read the leader's distance and bearing: a state with neither
# (and no transition to a state acting on the leader) sees of other robots only whether a
# leader is in view (fsm.Tables.peers; the leader-lost counter needs that every step)
PEER_EVENTS = (
    EV_SEE_RECRUITER,
    EV_BEHIND_ASSIGNED,
    EV_BEHIND_FREE_DONE,
    EV_BEHIND_PAIR,
    EV_BEHIND_FREE,
    EV_FOLLOWER_SEEN,
    EV_STALLED_ALONE,
)
PEER_ACTIONS = (A_FOLLOW,)

# LED colours a state shows (camera.py sees them); a robot carrying the `flagged` memory
# bit shows `flagged` instead of `white`
LEDS = {
    "off": LED_OFF,
    "white": LED_WHITE,
    "purple": LED_PURPLE,
    "recruiter": LED_RECRUITER,
    "flagged": LED_FLAGGED,
}

# memory bits a state sets on entry, kept for the rest of the trial
F_RECRUIT_DONE = 1  # went through the recruitment decision: never recruits again
F_FLAGGED = 2  # stayed behind while a partner recruits: shows the flagged colour
# in every white state, so newcomers see recruitment is assigned
FLAGS = {"recruit_done": F_RECRUIT_DONE, "flagged": F_FLAGGED}

# where a strategy's alpha (thesis Fig. 3.3a: the prey's bearing against the goal's) comes from
ALPHA_ODOMETRY = 0  # the odometry estimate of the nest's direction (the thesis)
ALPHA_BEACON = 1  # a goal beacon seen by the camera at any range (Chen et al. 2015)
ALPHA_SOURCES = {"odometry": ALPHA_ODOMETRY, "beacon": ALPHA_BEACON}

# work the decide stage does only for strategies whose events need it (Tables.needs bits)
NEED_PROGRESS = 1  # track each robot's odometry progress (stalled, stalled_alone)
NEEDS_OF_EVENT = {EV_STALLED: NEED_PROGRESS, EV_STALLED_ALONE: NEED_PROGRESS}
