# swarmvec: the thesis set-up (Tables 4.1, 4.2) and the calibrated constants.
# Every key here is reachable from the command line by its path, e.g.
#   python -m swarmvec.sweep prey_mass=3,4.5 recruit=on,off robot.motor.gear_ratio=25
defaults:
  - schema              # typed schema (swarmvec/schema.py): typos and wrong types are rejected
  - arena: thesis
  - robot: thesis
  - prey: thesis
  - sensors: thesis
  - controller: thesis
  - strategy: thesis    # the controller's states and transitions (conf/strategy/, docs/strategies.md)
  - _self_
  - scenario: thesis    # after _self_: a scenario may set any key above (n_robots, prey_mass,
                        # arena, prey); the command line still overrides it

prey_mass: 3.0        # kg; thesis Table 4.1: {3, 4.5}
recruit: true         # thesis section 3.3; accepts on/off/true/false
n_robots: 5           # thesis Table 4.1
trials: 50            # per grid point; thesis ran 50 per prey mass
seed: 0               # master seed; each trial's seed is derived from it and the trial index
out: null             # output directory; null = a new one under results/
quiet: false          # no progress bar
record: prey          # prey | robots (robots adds poses and FSM states for replays)
cluster: null         # null: one process, one batch; local | tcp://HOST:PORT | slurm | pbs: shards on
                      # Dask workers (pip install 'swarmvec[dask]'; README "From a laptop to a cluster")
workers: null         # cluster=local: worker processes (null: one per core); slurm/pbs: jobs
shard_trials: null    # trials per shard (null: chosen from the grid and the workers)
record_every_s: 0.1   # s between recorded samples (trajectories.parquet, robots.parquet); a whole number of sim.dt_s

sim:
  dt_s: 0.01                 # thesis section 2.3: steps of 0.01 s
  max_steps: 50000           # thesis section 2.3: at most 50,000 steps (500 s)
  success_dist_m: 0.8        # |prey - nest| < 0.8 m counts as transported: the thesis's 11.27 m
                             # path is the 12.07 m from start to nest minus this
  time_limit_s_per_kg: 100.0 # thesis 4.3.1: 300 s at 3 kg, 450 s at 4.5 kg
  contact_iterations: 5      # thesis 2.2.5: steps (2)-(3) repeated five times (passes of the
                             # contact solve, swarmvec/contacts.py; they stop early when settled)
  contact_slop_m: 0.002      # not in the thesis: overlap left alone (2 mm, 1 % of a robot radius),
                             # so resting contacts do not chatter (Box2D: 5 mm)
  contact_bias: 0.2          # not in the thesis: share of the overlap beyond the slop removed per
                             # step (Baumgarte; Box2D and Chipmunk use 0.1-0.2)
  restitution_threshold_mps: 0.2  # not in the thesis: impacts slower than this do not rebound. A
                             # robot pushing the prey gains at most 23.3 N / 3 kg x 0.01 s = 0.08 m/s
                             # per step; rebounding at that speed, it would be back within two
                             # steps at ~0.16 m/s and bounce for ever, hammering the prey. Above
                             # 2 x 0.08 it stays on the prey and pushes; robots that meet driving
                             # (0.3-0.9 m/s) rebound with e as eq. 2.8 says
  gravity_mps2: 9.81
  grid_min_robots: 13        # from this swarm size a uniform grid finds each robot's neighbours
                             # (speed only: results are bit-identical either way)
