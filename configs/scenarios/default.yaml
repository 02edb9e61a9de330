# Default scenario: the unprotected left turn with randomized initial conditions.
# Every key is listed with its default; other scenario files only change a few.
# Waypoint boxes are in each vehicle's canonical frame (it approaches from the south),
# x [m], y measured from the stop line [m] (canonical y - R); v_c the cruise speed [m/s],
# tau the wait at the stop line [s] (0: no stop); nominal the lane-centre waypoints
# (x2, y2, x3, y3) [m] of the nominal strategy.
name: default
description: >
  Ego (autonomous) turns left from the south arm; the oncoming opponent (human) drives
  straight from the north arm. Initial distances and speeds are sampled per episode.
road:
  lane_width: 3.5      # l [m] (Table I)
  R: 80.0              # distance to the stop line / turn point p1 [m] (Table I)
safety:
  ttc: 2.0             # [s] (Table I)
  d_safe: 0.2          # [m] (Table I)
  v_max: 13.0          # [m/s] (Table I)
  # [choice: g-crit] the paper names G_crit but gives no value; 1 m as in DESIGN.md
  g_crit: 1.0          # [m] (eq. 9)
payoff:
  # [choice: payoff-weights] eq. 13 asks 0 <= w_i <= 1 and gives no values: equal weights
  w_safe: 0.5          # w1 (eq. 13)
  w_eff: 0.5           # w2 (eq. 13)
  penalty_lambda: 1000.0   # lambda (eq. 16, Table I)
  # [choice: infeasible-violation] a finite C for a path that cannot be built, above any
  # reachable violation (an ellipse term is at most 1); [choice: off-road-scale] the
  # off-road distance [m] divided by 1 m enters C as the other violations do
  infeasible_violation: 10.0   # C of a path the G2 fit cannot make [-] (eq. 16)
  off_road_scale: 1.0  # [m]
# [choice: time-grid] the paper gives no step or horizon: 0.05 s over 12 s covers a crossing
time:
  dt: 0.05             # [s]
  horizon: 12.0        # [s]
  decision_interval: 0.5   # [s] (receding mode)
  episode_duration: 30.0   # [s] longest receding episode (each decision still looks horizon ahead)
ego:
  approach: south
  route: left
  # [choice: default-starts] the sampled starts (the paper has two scenes, no ranges)
  distance: [40.0, 90.0]   # centre before p1 [m], sampled
  speed: [6.0, 13.0]       # [m/s], sampled
  # length, width [m] (Table I), kappa_max [1/m], a_max, b_max, a_lat_max [m/s^2];
  # [choice: vehicle-limits] kappa_max and the speed plan's limits are not in the paper
  vehicle: {length: 3.9, width: 1.9, kappa_max: 0.3, a_max: 2.0, b_max: 4.0, a_lat_max: 3.0}
opponent:
  approach: north
  route: straight
  distance: [60.0, 130.0]
  speed: [8.0, 13.0]
  vehicle: {length: 3.9, width: 1.9, kappa_max: 0.3, a_max: 2.0, b_max: 4.0, a_lat_max: 3.0}
players: {ego: gtp, opponent: gtp}   # default agents of `gtp-udrive simulate`
# [choice: strategy-boxes] the paper gives no bounds on W_p: boxes around the lane centre
# where the G2 fits stay feasible, and the speed plan's [0, V_max] x [0, 6 s]
strategy_boxes:
  left:
    x2: [-1.0, 1.75]
    y2: [2.5, 5.0]
    x3: [-7.0, -3.5]
    y3: [4.6, 5.9]
    v_c: [0.0, 13.0]
    tau: [0.0, 6.0]
    nominal: [0.4, 3.8, -5.0, 5.25]
  straight:
    x2: [1.0, 2.5]
    y2: [2.0, 5.0]
    x3: [1.0, 2.5]
    y3: [5.5, 8.5]
    v_c: [0.0, 13.0]
    tau: [0.0, 6.0]
    nominal: [1.75, 3.5, 1.75, 7.0]
  right:
    x2: [2.0, 3.0]
    y2: [0.5, 1.0]
    x3: [3.5, 6.5]
    y3: [1.2, 2.3]
    v_c: [0.0, 13.0]
    tau: [0.0, 6.0]
    nominal: [2.5, 0.75, 5.0, 1.75]
