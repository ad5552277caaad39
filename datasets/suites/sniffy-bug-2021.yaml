# The Sniffy Bug paper's protocol (Duisterhof et al. 2021, section VI): AutoGDM-style random
# 10 x 10 m indoor environments, 3 agents, 100 s runs, success within 1.5 m of the source, the
# paper's simulator rules (Swarmulator's code), an ideal gas reading.
# Version 2 (2026-12-22): a test split of 10 drawn at evaluation time (--test-seed N); failed
# runs count as misses. The paper's never time (100 s, its run length) is kept.
suite: sniffy-bug-2021
version: 2
description: the Sniffy Bug paper's protocol on ten 10 x 10 m generated environments
dataset:
  count: 10  # the dev split
  seed: 2021
  test_count: 10  # a test split: --test-seed N
  preset: classic
  config:
    case:
      cells_between_levels: 2  # version 1's mesh (the default before 2026-12-22)
    solve:
      resample: binned  # version 1's wind export (the default before 2026-12-22), so a fresh build gives version 1's scores
protocol:
  rules: swarmulator
  agents: 3
  run_length: 100
  success_radius: 1.5
  repeats: 10
  gas_sensor: ideal
# The data the figures in docs/benchmark.md were scored on, array for array (bench says whether a
# build matches; --suite-data scores the published archive itself).
published:
  dev: d524dc6e8c579ee8eae9f585edac9555bbdd7cf869e0217e5964e33a2118b237
  test-7: f0e127082a97c3df9fd2ae92611347cbbf1a37ea78b4435102d867520850a731
