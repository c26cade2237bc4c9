# @package _global_
# The thesis's arena and task (Table 4.1) with a rectangular prey: 2.0 x 1.4 m, the thesis
# disc's mass (prey_mass, swept as 3, 4.5) and about its size (2.8 m^2 against pi m^2; its
# circumscribed radius is 1.22 m, the disc's 1 m), long side along x at the start. It
# turns when pushed off its centre; the floor resists with mu m g (eq. 2.7) and a torque
# mu m g r_eff, r_eff = 0.66 m its footprint's mean distance from its centroid (shapes.py,
# docs/physics.md#a-polygon-prey). prey.radius_m is not read (the polygon's outline is).
scenario:
  name: polygon
  segments: []
  boxes: []
  discs: []
prey:
  shape: polygon
  vertices_m:                      # body frame, counter-clockwise, centroid at the origin
    - [-1.0, -0.7]
    - [1.0, -0.7]
    - [1.0, 0.7]
    - [-1.0, 0.7]
