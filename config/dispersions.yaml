# Monte Carlo dispersions of the closed loop (gnc montecarlo, gnc track --dispersion-seed S). See
# docs/montecarlo.md. Every value below is also the built-in default (adcs_tracker.dispersions.DEFAULTS);
# a key left out keeps its default, an unknown key is refused. All 1-sigma values are per component of a
# zero-mean Gaussian unless said otherwise; 0 switches a dispersion off. The tracker is always designed on
# the nominal spacecraft (Table 1); only the plant, the sensors and the actuators are dispersed.
inertia:
  mode: principal          # principal: sample principal moments and rotate the principal axes (physical
                           #   by construction: a sample violating J1 + J2 >= J3 is drawn again);
                           # percent: perturb the 6 independent elements of the nominal J by up to
                           #   +-percent (uniform; moments of themselves, products of inertia of the
                           #   mean moment), drawn again until physical; none: the nominal J
  moment_sigma: 0.05       # [-] relative 1-sigma of each principal moment (principal mode)
  axis_sigma_deg: 2.0      # [deg] 1-sigma angle of the random rotation of the principal axes
  percent: 0.10            # [-] half-width of the uniform element perturbation (percent mode)
  max_draws: 100           # give up (error) after this many non-physical draws of one run
wheels:
  misalignment_deg: 0.5    # [deg] 1-sigma tilt of each spin axis about a random perpendicular axis
                           #   (the axis keeps its length |a_i|, 0.99619 for Table 1)
  torque_scale_sigma: 0.02 # [-] 1-sigma of each motor's torque scale error: applied = (1 + e_i) commanded
actuators:
  torque_lsb: 1.0e-5       # [N m] quantization of the commanded torque (0: none)
  command_delay_steps: 1   # 0 or 1: the command computed from state k acts on step k + 1 (step 0 gets the
                           #   command of state 0)
sensors:                   # the tracker's measured state without an estimator (gnc montecarlo); with
                           #   --onboard the sensors of config/sensors.yaml and the MEKF replace these
  attitude_noise_arcsec: 10.0  # [arcsec] 1-sigma white attitude noise per body axis
  rate_noise: 1.0e-5       # [rad/s] 1-sigma white rate noise per axis
  rate_lsb: 1.0e-6         # [rad/s] quantization of the measured rate (0: none)
  momentum_noise: 1.0e-4   # [N m s] 1-sigma white noise of each measured rotor momentum
initial:
  attitude_error_deg: 0.5  # [deg] 1-sigma initial attitude error per body axis
  rate_error: 1.0e-3       # [rad/s] 1-sigma initial rate error per axis
disturbances:
  constant_torque: 1.0e-5  # [N m] 1-sigma constant body disturbance torque per axis
  gravity_gradient: true   # 3 mu / R^3 (n x J n) with the run's J along the scenario's orbit
  scenario: scenario_default.yaml   # the scenario whose orbit gives R(t) (found like every config file)
onboard_sensors:           # gnc montecarlo --onboard only: each run's gyro and star tracker are units whose
                           #   noise differs from config/sensors.yaml's datasheet values (which the filter
                           #   keeps): value = datasheet x exp(sigma N(0, 1)), log-normal, per run (the
                           #   per-unit bias, scale factor and misalignment are drawn per run already)
  gyro_arw_sigma: 0.10     # [-] relative 1-sigma of the unit's angle random walk. Assumed: tactical-grade
                           #   MEMS datasheets (STIM300 class) quote a typical ARW, not its unit-to-unit
                           #   spread; 10% keeps the typical figure a typical unit's
  gyro_rrw_sigma: 0.20     # [-] relative 1-sigma of the unit's rate random walk. Assumed, wider than the
                           #   ARW's: the class's datasheets give no RRW at all (config/sensors.yaml)
  star_tracker_noise_sigma: 0.10   # [-] relative 1-sigma of the cross-boresight and of the roll noise (one
                           #   draw each). Assumed: the accuracy of the class depends on the number and
                           #   brightness of the stars in the field of view, which the datasheet averages
