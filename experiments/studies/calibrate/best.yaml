controller.walk.turn_rate_hz: 0.13808273733133472
controller.walk.turn_sigma_deg: 57.05614292016909
controller.prepare.alpha_behind_deg: 49.1728943437382
controller.prepare.free_dist_m: 0.5023046911928126
controller.prepare.free_angle_deg: 44.53438955544219
controller.transport.alpha_realign_deg: 86.54304567093776
controller.transport.slide_gain: 0.002932996916492391
controller.recruitment.wait_timeout_s: 28.307146887412742
