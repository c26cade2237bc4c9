# @package _global_
# The thesis's arena (Table 4.1) with obstacles between the prey and the nest (the thesis's
# discussion, 5.1, names handling obstacles in the arena as a next step). The straight line from the prey (11.5, 7.5) to the nest
# (1.2, 1.2) is cut by a wall and a crate and passes pillars; every obstacle leaves room
# (>= 1 m) to go round it. Robots are placed clear of the obstacles (state._place).
scenario:
  name: obstacles
  segments:                       # [x0, y0, x1, y1] m
    - [8.5, 3.6, 8.5, 6.4]        # a 2.8 m wall across the straight path, 3 m from the prey
  boxes:                          # [x_lo, y_lo, x_hi, y_hi] m
    - [5.0, 3.4, 5.8, 4.2]        # a 0.8 m crate on the straight path
  discs:                          # [x, y, radius] m
    - [10.2, 4.6, 0.3]            # pillars beside the path
    - [7.0, 6.6, 0.3]
    - [3.2, 2.7, 0.25]
