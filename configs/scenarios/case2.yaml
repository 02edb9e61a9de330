# Paper, case 2: the opponent reaches the conflict zone first; the ego stops at the
# line for an interval (paper: 2.85 s to 5.76 s) and crosses after the opponent cleared.
name: case2
description: The ego is close and slow, the opponent fast; the ego yields at the line.
ego: {distance: 18.0, speed: 7.0}
opponent: {distance: 55.0, speed: 13.0}
