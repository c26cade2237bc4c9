# The behaviour-based controller of thesis chapter 3. The thesis gives no thresholds or
# gains; each value below was chosen for what it means physically, and those marked
# (fitted*) were then calibrated against the thesis's Tables 4.3 and 4.4, once for all seeds
# (experiments/calibrate.py checks the bands); the others are set by hand, as said there.
# Speeds are fractions of the full motor voltage.
# (fitted*): behaviour constants the thesis does not give, fitted by CMA-ES to the thesis's
# Tables 4.3/4.4 (path length, transport time) and success counts with the sequential-impulse
# contact solver, together with the motor's stall push (conf/robot/thesis.yaml):
# experiments/study_calibrate.py, outputs and held-out validation in
# experiments/studies/calibrate/ (CMA-ES's recommendation, its mean: of the three candidates
# validated, all holding every acceptance band on the held-out trials, the one with the
# lowest held-out discrepancy; rounded to 3 digits).
# The strategy (states, transitions) is the `strategy` config group (conf/strategy/); these
# are the gains and times its behaviours and events read.
walk:                      # correlated random walk (thesis 3.3.1, [9])
  speed: 1.0               # full voltage: 0.43 m/s (with the fitted walk the first robot finds the prey
                           # in ~20 s, median)
  turn_rate_hz: 0.0507     # new heading drawn at Poisson times: mean run 19.7 s, ~8 m (fitted*)
  turn_sigma_deg: 76.8     # persistence: a new heading is the old one + N(0, 76.8 deg) (fitted*)
  heading_gain: 1.5        # turn command per radian of heading error
avoid:
  ir_threshold: 0.5        # proximity 1 - d/0.8 above which the robot avoids: d < 0.4 m
  time_s: 1.0              # turn away for this long, then walk again
  turn: 0.8                # turn command while avoiding, on the spot (not calibrated: a brisk turn
                           # that still leaves the IR time to see the gap open)
  reverse_proximity: 0.8   # this close (proximity 0.8: d < 0.16 m) the robot also backs off ...
  reverse_speed: 0.2       # ... slowly, so that it does not turn its rim into the obstacle
approach:
  speed: 0.8
  near_m: 0.15             # rim-to-rim distance at which the robot starts circling the prey
  bearing_gain: 2.0        # turn command per radian of prey bearing: full turn at ~30 deg off
follow:
  speed: 0.8
  min_dist_m: 0.5          # keep this far behind the leader
  lost_s: 1.0              # leader unseen this long: walk again
  bearing_gain: 2.0        # turn command per radian of the leader's bearing, as approach
prepare:                   # circle the prey by wall following (thesis 3.3.2, Fig. 3.3)
  circle_speed: 0.6
  gap_m: 0.08              # rim-to-rim distance kept while circling
  gap_gain: 4.0            # turn command per metre of gap error
  bearing_gain: 2.0        # turn command per radian away from keeping the prey abeam
  alpha_behind_deg: 58.8   # |alpha| below this: the robot is behind the prey (Fig. 3.3a) (fitted*)
  free_dist_m: 0.547       # a robot nearer than this, centre to centre, (fitted*)
  free_angle_deg: 52.7     # and within this angle of the prey's bearing, takes the spot (Fig. 3.3b)
                           # (fitted*)
  alpha_from: robot        # alpha's nest direction from the robot's own estimated position (thesis
                           # 3.3.2); `prey`: from the prey's estimated position, so that alpha is
                           # the push's angle off the prey-nest line at any range (not the thesis)
transport:                 # face the prey and push (thesis 3.3.4)
  push_speed: 1.0
  face_gain: 2.0           # turn command per radian of prey bearing
  slide_gain: 0.0007       # aim off the prey's centre by this x alpha to slide towards alpha = 0
                           # (fitted*)
  slide_max_deg: 30.0      # at most this far off the centre
  alpha_realign_deg: 93.1  # |alpha| above this: reposition (prepare again) (fitted*)
  prey_lost_s: 0.5         # prey unseen this long, in any prey state: search again
recruitment:               # thesis 3.3.3; used only when recruit is on
  wait_timeout_s: 30.5     # a robot waiting alone behind the prey gives up, pushes and flags
                           # (fitted*)
  wait_face_gain: 1.5      # while waiting, turn command per radian of prey bearing (holds the spot
                           # facing the prey, gentler than approach: no overshoot on the spot)
  pair_dist_m: 0.9         # a white robot this near while waiting behind the prey: a partner is ready
  pair_min_wait_s: 1.0     # only a robot that has waited this long recruits (breaks the tie)
  speed: 0.6               # the recruiter goes "slowly" towards the nest (0.25 m/s)
  out_timeout_s: 20.0      # and turns back after this long if it has found nobody
  nest_reached_m: 1.0      # or once odometry puts it this close to the nest
  heading_gain: 1.5        # turn command per radian of heading error, to the nest and back to the
                           # remembered prey (odometry frame)
  ir_steer_gain: 1.5       # heading error added per unit of IR proximity difference (right - left):
                           # steers round robots and walls on the way
stagnation:                # stagnation recovery (Kube & Bonabeau 2000; events stalled, stalled_alone)
  stall_s: 5.0             # no progress for this long since entering the state: stalled. Not
                           # calibrated: a pushed prey that moves goes 5 cm in well under 5 s
  progress_m: 0.05         # odometry displacement that counts as progress
  realign_s: 3.0           # strategy stagnation: circle the rim this long for a new pushing angle
  reposition_s: 2.0        # and, stalled again, back off this long before leaving along the rim
                           # (conf/strategy/stagnation.yaml: turn_away, leave, come_back)
  back_off_speed: 0.5      # reverse speed while backing off
occlusion:                 # occlusion-based transport (Chen et al. 2015; goal_occluded, goal_visible)
  margin_deg: 5.0          # not in Chen et al. (0 there): a goal within 5 deg of the prey's
                           # silhouette edge counts as visible, so that bearing noise (0.05 rad =
                           # 2.9 deg) does not toggle push and circle at the edge, where a push
                           # moves the prey mostly sideways
