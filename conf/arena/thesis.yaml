# Thesis Table 4.1.
width_m: 14.0
height_m: 10.0
wall_restitution: 1.0   # not in the thesis; walls take e = min(e_wall, e_body) = the body's own (eq. 2.8)
nest_x_m: 1.2
nest_y_m: 1.2
nest_radius_m: 0.2
start_x_m: [1.0, 7.0]   # robots start uniformly in this box (Table 4.1)
start_y_m: [1.0, 5.0]
start_heading_deg: 135.0  # heading uniform in [-135, 135] deg, i.e. [-3pi/4, 3pi/4] (Table 4.1)
