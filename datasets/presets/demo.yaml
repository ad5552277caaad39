# The README demo: one classic environment with AutoGDM's defaults (10 x 10 m, 0.1 m cells, 2 m
# high), a steady OpenFOAM solve and 60 s of ethanol filaments. Each section holds the options of
# one stage (autogdm <stage> --help).
envgen:
  seed: 7
  preset: classic
  size: 10x10
  cell: 0.1
  height: 2.0
case:
  seed: 7
  inlet_speed: 1.0
solve:
  np: 2
  residual: 1e-3
disperse:
  seed: 7
  sim_time: 60
  filaments_per_s: 100
bench:
  repeats: 10
  controller:
    - sniffy-bug:evolved
    - sniffy-bug:manual
    - pso
    - ecoli
    - random-walker
    - dung-beetle
    - surge-cast
    - gradient
    - surge-map
