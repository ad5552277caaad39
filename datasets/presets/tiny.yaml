# Tiny environments for tests and quick tries: a 4 x 3 m room with one box (about 12k CFD cells,
# a few seconds of OpenFOAM), 10 s of gas.
envgen:
  size: 4x3
  rooms: 1
  boxes: 1
  short_walls: 0
disperse:
  sim_time: 10
