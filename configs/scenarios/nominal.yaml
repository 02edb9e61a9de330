# Paper, "Crossing without running GTP-UDRIVE: nominal case": both keep their nominal
# strategies (lane centre, cruise at the initial speed, no stop) and arrive together.
name: nominal
description: Both vehicles enter the conflict zone together; nominal strategies collide.
ego: {distance: 80.0, speed: 13.0}
opponent: {distance: 110.0, speed: 13.0}
players: {ego: nominal, opponent: nominal}
