# The README demo: one small classic environment, AutoGDM's defaults (10 x 10 m, 0.1 m cells,
# 2 m high). Each section holds the options of one stage (see autogdm <stage> --help).
envgen:
  seed: 7
  preset: classic
  size: 10x10
  cell: 0.1
  height: 2.0
stl:
  binary: false
