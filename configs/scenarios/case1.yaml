# Paper, case 1: both vehicles running GTP-UDrive: both cross without stopping and
# without collision, the ego's waypoints adjusted.
# [choice: case1-starts] The paper runs case 1 from the nominal case's initial conditions.
# Here case 1 keeps the starts the nominal scenario had before it was made to enter
# together (nominal.yaml): ego 80 m and opponent 110 m before their lines, both at 13 m/s,
# where the nominal strategies collide at 8.40 s. From nominal.yaml's starts (an opponent
# at 4 m/s) the equilibrium has both at 13 m/s, never in the box together (J = 0, min GTC
# 100 m): the game decides nothing there.
name: case1
description: Both at 13 m/s from 80 m and 110 m; both players solve the game.
ego: {distance: 80.0, speed: 13.0}
opponent: {distance: 110.0, speed: 13.0}
players: {ego: gtp, opponent: gtp}
