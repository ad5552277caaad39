# Larger and more cluttered than the paper's rooms, fewer agents, a tighter radius and a real
# (slow, noisy) MOX sensor, so that covering the arena by chance no longer finds the source.
# Time to source counts an agent that never arrives as the run length (never_time 0), not the
# paper's 100 s, which is shorter than these runs.
# The CFD mesh is 0.2 m throughout (surface and floor refinement off, walls two cells of the 0.1 m
# export grid thick so the mesh keeps them). Measured on two cores: at the default mesh a 20 x 20 m
# hall is 250k cells and 0.65 s per simpleFoam iteration (up to 1000); at 0.2 m the whole dataset
# (20 environments, every stage) took 52 min.
# Version 2 (2026-12-22): version 1's dev split (the same 20 environments, so the same data), and
# a test split of 10 drawn at evaluation time (--test-seed N: dataset seed N); leaderboards rank
# on the test split. Scores of version 2 count failed runs as misses.
suite: hard
version: 2
description: 20 x 20 m cluttered halls, 2 agents, 1.0 m, MOX at 4 Hz
dataset:
  count: 20  # the dev split (seed 4242): the environments controllers may be tuned on
  seed: 4242
  test_count: 10  # a test split: --test-seed N
  preset: cluttered
  config:
    envgen:
      size: 20x20
      boxes: 30:50
      short_walls: 12:24
      wall_thickness: 0.2
    case:
      surface_level: 0
      floor_level: 0
      cells_between_levels: 2  # version 1's mesh (the default before 2026-12-22)
    solve:
      resample: binned  # version 1's wind export (the default before 2026-12-22), so a fresh build gives version 1's scores
protocol:
  rules: swarmulator
  agents: 2
  run_length: 200
  success_radius: 1.0
  repeats: 10
  gas_sensor: mox
  sensor_rate: 4
  never_time: 0
# The data the figures in docs/benchmark.md were scored on, array for array (bench says whether a
# build matches; --suite-data scores the published archive itself).
published:
  dev: eb517f486168484c29614b4b7abd43f5ce5afa0d540668860014dd4737235ef0
  test-7: 1e8111ff0fbdb7f74d0e21474e07912693afe4198eb4eb7408807e0ded100ae0
