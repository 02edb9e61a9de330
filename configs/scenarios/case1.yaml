# Paper, case 1: the nominal scene, both vehicles running GTP-UDrive: both cross
# without stopping and without collision, the ego's waypoints adjusted.
name: case1
description: Nominal initial conditions; both players solve the game.
ego: {distance: 80.0, speed: 13.0}
opponent: {distance: 110.0, speed: 13.0}
players: {ego: gtp, opponent: gtp}
