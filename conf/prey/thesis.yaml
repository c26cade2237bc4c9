# Thesis Table 4.1 (the mass is the top-level factor prey_mass).
x_m: 11.5
y_m: 7.5
radius_m: 1.0
friction_coeff: 1.2     # mu in eq. 2.7
restitution: 0.5
