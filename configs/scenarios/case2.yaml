# Paper, case 2: the opponent reaches the conflict zone first; the ego stops at its
# line (paper: from 2.85 s to 5.76 s) and crosses after the opponent has cleared.
name: case2
description: The ego is close to its line and slow, the opponent fast; the ego yields at the line.
ego: {distance: 14.0, speed: 4.0}
opponent: {distance: 65.0, speed: 13.0}
players: {ego: gtp, opponent: gtp}
