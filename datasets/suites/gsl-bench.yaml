# GSL-Bench's protocol (Erwich et al., ICRA 2024) as far as 2.5-D environments allow: one
# agent, 300 s runs, success within 1.0 m, a MOX sensor read at 4 Hz, 90 runs per environment
# (GSL-Bench: 9 start positions x 10 runs; here 90 drawn starts). GSL-Bench's own scenes are
# Isaac Sim warehouses; these are generated offices.
# Version 2 (2026-12-22): an agent that never arrives counts the run length (300 s) in the time
# to source, not 100 s (arriving at 250 s no longer scores worse than never arriving); a test
# split of 10 drawn at evaluation time (--test-seed N); failed runs count as misses.
suite: gsl-bench
version: 2
description: GSL-Bench's protocol (one agent, 300 s, 1.0 m, MOX at 4 Hz) on ten office environments
dataset:
  count: 10  # the dev split
  seed: 2024
  test_count: 10  # a test split: --test-seed N
  preset: office
  config:
    case:
      cells_between_levels: 2  # version 1's mesh (the default before 2026-12-22)
    solve:
      resample: binned  # version 1's wind export (the default before 2026-12-22), so a fresh build gives version 1's scores
protocol:
  rules: swarmulator
  agents: 1
  run_length: 300
  success_radius: 1.0
  repeats: 90
  gas_sensor: mox
  sensor_rate: 4
  never_time: 0  # the run length
# The data the figures in docs/benchmark.md were scored on, array for array (bench says whether a
# build matches; --suite-data scores the published archive itself).
published:
  dev: 1f8e85f0006fd2e90fb818515f82c40e5cd98ff66512134c2320f634048cbaa2
  test-7: b747388b357a68866031630fbade598f95742660d6498a9bac795a5ac7ab652e
