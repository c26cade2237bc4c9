# Geometry: thesis Table 4.2. Noise levels: not in the thesis; chosen as typical of
# cheap hardware (a few per cent), and the behaviour is calibrated with them on.
ir:
  offset_deg: 45.0        # sensors at +-pi/4 from the heading
  opening_deg: 60.0       # 3 rays over an opening of pi/3
  range_m: 0.8
  noise_sigma: 0.05       # S' = S N(1, sigma), eq. 2.1; the reading is proximity 1 - d/range
bumper:
  span_deg: 60.0          # 5 bumpers over [-pi/3, pi/3] on the front rim
  size_m: 0.05            # 0.05 x 0.05 squares
camera:
  range_m: 1.0            # to the prey's and the nest's rim, to a robot's LED (its centre)
  dist_noise_sigma: 0.05  # multiplicative, as eq. 2.1
  bearing_noise_rad: 0.05 # additive
odometry:
  wheel_noise_sigma: 0.05 # per-step multiplicative noise on each wheel's speed (slip)
