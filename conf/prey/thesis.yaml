# Thesis Table 4.1 (the mass is the top-level factor prey_mass).
x_m: 11.5
y_m: 7.5
radius_m: 1.0
friction_coeff: 1.2     # mu in eq. 2.7
restitution: 0.5
shape: disc            # disc (radius_m) or polygon (vertices_m); conf/scenario/polygon.yaml
vertices_m: []         # a polygon's vertices [x, y] (m) in its body frame: counter-clockwise,
                       # centroid at the origin, convex, 3 to 8 of them (swarmvec/shapes.py);
                       # they give its orientation at the start (angle 0)
