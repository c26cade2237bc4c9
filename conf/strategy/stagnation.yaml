# The thesis's strategy without recruitment, plus stagnation recovery after Kube & Bonabeau
# (2000): a pusher whose own progress stops (it has moved less than
# controller.stagnation.progress_m in controller.stagnation.stall_s) first realigns -- it
# circles the rim for controller.stagnation.realign_s and pushes again from a new angle --
# and if stalled again, repositions: it backs off for controller.stagnation.reposition_s,
# turns to head along the rim and walks on, blind to the prey, out of the camera's range,
# then heads back to where it last saw the prey and approaches it from there: ~35 deg round
# the prey from where it left when nothing is in its way (a robot's width is 19 deg seen from
# the prey's centre). Something in its way cuts the walk short (it turns away and comes back
# from there), so in a crowd it comes back nearer. recruit has no effect.
# Format: docs/strategies.md. Transitions are tried in the order listed.
about: thesis without recruitment, plus realign / reposition when stalled (Kube & Bonabeau 2000)
cite: "C. R. Kube, E. Bonabeau. Cooperative transport by ants and robots. Robotics and Autonomous Systems 30(1-2):85-101, 2000"
start: walk
alpha: odometry
states:
  walk:
    action: walk
    led: off
    transitions:
      - prey_seen: approach
      - leader_seen: follow
      - obstacle: avoid
  avoid:
    action: avoid
    led: off
    timeout: controller.avoid.time_s
    transitions:
      - timeout: walk
      - prey_seen: approach
  approach:
    action: approach
    led: white
    transitions:
      - prey_lost: walk
      - prey_near: circle
  follow:
    action: follow
    led: purple
    transitions:
      - prey_seen: approach
      - obstacle: avoid
      - leader_lost: walk
  circle:
    action: circle
    led: white
    transitions:
      - prey_lost: walk
      - behind_free: push
  push:
    action: push
    led: white
    pusher: true
    transitions:
      - prey_lost: walk
      - align_lost: circle
      - stalled: realign
  # stagnation recovery, step 1: a new pushing angle
  realign:
    action: circle
    led: white
    timeout: controller.stagnation.realign_s
    transitions:
      - prey_lost: walk
      - timeout: push_again
  push_again:
    action: push
    led: white
    pusher: true
    transitions:
      - prey_lost: walk
      - align_lost: circle
      - stalled: reposition
  # step 2: leave and come back elsewhere. Backing off alone is not enough: 2 s leave the robot
  # 0.4 m from the rim, where the camera (1 m) still sees the prey, and searching from there
  # approached the spot it had left. So the robot does not react to the prey until come_back.
  reposition:
    action: back_off
    led: off
    timeout: controller.stagnation.reposition_s
    transitions:
      - timeout: turn_away
  turn_away:                # turn on the spot, away from the side whose IR reads more (a neighbour)
    action: avoid
    led: off
    timeout: 1.0            # the avoid turn (controller.avoid.turn) turns it 96 deg in 1 s (90-98,
                            # 5th to 95th percentile, in the runs measured): from facing the
                            # prey to heading along its rim
    transitions:
      - timeout: leave
  leave:                    # walk on (the random walk, from its heading along the tangent), ignoring the prey
    action: walk
    led: off
    timeout: 3.0            # 1.3 m at the walk's 0.43 m/s: from 1.62 m from the prey's centre to
                            # 2.2 m, 35 deg round it and just out of the camera's range (1 m from
                            # the rim); longer walks add less angle per second away, and in the
                            # thesis arena the prey starts 1.5 m from two walls
    transitions:
      - obstacle: dodge
      - timeout: come_back
  dodge:                    # something in the way: turn away from it, then come back from here
    action: avoid
    led: off
    timeout: controller.avoid.time_s
    transitions:
      - timeout: come_back
  come_back:                # head for the prey's last seen position (odometry) until in view
    action: to_prey
    led: off
    timeout: 10.0           # 2.5 m at controller.recruitment.speed (0.25 m/s); the prey is back in
                            # view within 1.8 s in 95 % of the returns measured (the walk ends
                            # 0.2 m beyond the camera's range), so a robot still looking after
                            # 10 s has been misled (odometry, or the prey moved): search
    transitions:
      - timeout: walk
      - prey_seen: approach
