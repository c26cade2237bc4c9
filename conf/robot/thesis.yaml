# Body: thesis Table 4.1. Motor and drive train: not in the thesis; physical choices for a
# 3 kg, 0.2 m robot: a robot's stall push is 23.3 N, below the 3 kg prey's 35.3 N floor
# friction (one robot alone cannot move it) and, for two, below the 4.5 kg prey's 53 N (three
# are needed: the thesis's working assumption, 3.3, "Preparing for transporting the
# prey"); two move the 3 kg prey. Any stall push
# in (17.7, 26.5) N keeps those facts (tests/test_crosscheck.py checks them through the
# physics). Within that range the winding's resistance, which sets the stall push, was fitted
# with the behaviour constants (experiments/study_calibrate.py): nothing else pins it, and it
# sets how much the heavier prey slows the team (n F(v) = mu m g), Table 4.4's 1.7-1.9x.
# Free-running speed 0.43 m/s (dynamics.steady_speed).
mass_kg: 3.0
radius_m: 0.2                 # also the half wheel base R in eq. 2.3
restitution: 0.5
inertia_kgm2: 0.06            # I-bar in eq. 2.5b: a uniform disc, m r^2 / 2
lin_damping_nspm: 2.0         # alpha in eq. 2.5a: rolling resistance, ~1 N at 0.5 m/s
rot_damping_nms: 0.1          # beta in eq. 2.5b
wheel_radius_m: 0.05          # A = 1/r_w and B = R/r_w in eq. 2.5
sideways: skid                # what a contact does across a robot's heading (contacts.py):
                              #  skid: the thesis's model (eq. 2.6d-e moves a robot along its heading;
                              #   the collision response may move it any way for that step, then only
                              #   the speed along the heading is kept: the sideways slip is damped
                              #   within the step). The thesis's results rely on it: robots are
                              #   "pushed out of their position by other robots" (4.3.5).
                              #  grip: the wheels' sideways Coulomb friction, wheel_grip_coeff below;
                              #   the thesis's controller does not work with it (robots that push from
                              #   the wrong side are not pushed out of the way: 4/25 transports at 3 kg, 0/25 at 4.5 kg)
wheel_grip_coeff: 0.8         # sideways=grip only: rubber on a hard floor; a robot slides sideways
                              # when pushed across its heading harder than 0.8 x 3 kg x g = 23.5 N
motor:                        # eq. 2.2: a small 12 V gear motor
  voltage_max_v: 12.0
  torque_const_nmpa: 0.06     # c_t; equal to c_e in SI units for an ideal DC motor
  emf_const_vspr: 0.06        # c_e: no-load shaft speed 12/0.06 = 200 rad/s, 0.5 m/s at the rim
  resistance_ohm: 24.7        # R: a small winding; stall current 0.49 A, stall torque 0.029 N m at the shaft
                              # (fitted in 23.5-30 ohm, 24.5-19.2 N, with the behaviour constants)
  coulomb_nm: 0.001           # c_C: brush and bearing friction
  viscous_nmspr: 1.0e-5       # c_v
  gear_ratio: 20.0            # G: stall torque 0.58 N m at each wheel: 11.7 N, 23.3 N per robot, so
                              # two robots move the 3 kg prey (35 N) but the 4.5 kg one (53 N) needs three
