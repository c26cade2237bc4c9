"""Colours and their meanings, shared by the figures (plots.py), the video (replay.py) and
the browser viewer (view.py), so a colour means the same thing everywhere. Hex strings,
so the viewer's script uses them as they are. No imports: reading results stays light."""

from __future__ import annotations

# a robot's LED colour (robots.parquet `led`) and what the controller shows with it
# (strategies.thesis: the LED of each FSM state)
LED_COLOURS = {
    "off": "#4d4d4d",
    "white": "#ffffff",
    "purple": "#8e44ad",
    "recruiter": "#ff7f0e",
    "flagged": "#17becf",
}
LED_MEANINGS = {
    "off": "LED off: searching",
    "white": "white: found the prey",
    "purple": "purple: following a finder",
    "recruiter": "orange: recruiter",
    "flagged": "cyan: pushing, recruitment assigned",
}

FLOOR = "#eeeeee"  # the arena floor: light grey, so that white robots show on it
WALL = "#000000"
ROBOT_EDGE = "#000000"  # every robot is outlined, whatever its LED colour
NEST = "#d62728"
SUCCESS_RING = "#d62728"  # dashed: the prey's centre inside it counts as transported
PREY = "#ffd700"
PREY_EDGE = "#b8860b"
PREY_PATH = "#b8860b"
IR_RAY = "#000000"
IR_SENSOR = "#d62728"
BUMPER = "#000000"
CAMERA = "#1f77b4"
SPEED = "#1f77b4"
PUSHERS = "#bbbbbb"
TIME_LIMIT = "#555555"  # the speed figure's time-limit line

# the FSM states in which a robot is at the prey (plots.pick_frame)
PREY_STATES = ("circle", "wait", "push", "push_flagged")
