# Larger and more cluttered than the paper's rooms, fewer agents, a tighter radius and a real
# (slow, noisy) MOX sensor, so that covering the arena by chance no longer finds the source.
# Version 0: the recipe is set, its tuning (environment size, run length, agents) against the
# random walker is not done yet; numbers on it will change with version 1.
suite: hard
version: 0
description: 20 x 20 m cluttered environments, 2 agents, 1.0 m, MOX at 4 Hz (untuned)
dataset:
  count: 20
  seed: 4242
  preset: cluttered
  config:
    envgen:
      size: 20x20
protocol:
  rules: swarmulator
  agents: 2
  run_length: 200
  success_radius: 1.0
  repeats: 10
  gas_sensor: mox
  sensor_rate: 4
