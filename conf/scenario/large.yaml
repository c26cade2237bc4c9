# @package _global_
# A large arena for large swarms: 40 x 30 m, 100 robots (sweep n_robots=50,100,200), and a
# heavier, larger prey that needs more pushers. A robot's stall push is 23.3 N
# (conf/robot/thesis.yaml); the 9 kg prey's floor friction is 1.2 x 9 x 9.81 = 106 N, so
# five robots are needed (four give 93 N), against two for the thesis's 3 kg prey. Its
# 1.5 m radius leaves room for them behind it (9.4 m of rim, a robot is 0.4 m wide).
scenario:
  name: large
  segments: []
  boxes: []
  discs: []
prey_mass: 9.0
n_robots: 100
arena:
  width_m: 40.0
  height_m: 30.0
  nest_x_m: 3.0
  nest_y_m: 3.0
  nest_radius_m: 0.4
  start_x_m: [1.0, 21.0]          # the thesis's start box scaled with the arena
  start_y_m: [1.0, 15.0]
prey:
  x_m: 33.0                       # 35.8 m from the nest (thesis: 12.1 m)
  y_m: 22.5
  radius_m: 1.5
sim:
  max_steps: 120000               # 1200 s: the time limit is 100 s/kg x 9 kg = 900 s
