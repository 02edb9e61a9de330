# Paper, "Crossing without running GTP-UDRIVE: nominal case": both keep their nominal
# strategies (lane centre, cruise at the initial speed, no stop), enter the conflict zone
# together (ego at 6.60 s, opponent at 6.65 s) and collide (7.85 s).
# [choice: nominal-starts] The paper gives no starts. The turning ego slows to 3.5 m/s in
# its curve: its centre reaches the opponent's lane 1.7 s after it enters the box. With
# both at 13 m/s the opponent has crossed by then, and they collide only when it enters
# 0.75-2.95 s after the ego (the former starts, opponent 110 m at 13 m/s, entered at
# 8.35 s against 6.60 s). An opponent 28.5 m before its line at 4 m/s enters with the ego
# and collides with it, both safety zones violated; the ego keeps Table I's R = 80 m at
# V_max. (Case 1 keeps the former starts: case1.yaml.)
name: nominal
description: Both vehicles enter the conflict zone together; nominal strategies collide.
ego: {distance: 80.0, speed: 13.0}
opponent: {distance: 28.5, speed: 4.0}
players: {ego: nominal, opponent: nominal}
