# AutoGDM's published settings (the Sniffy Bug paper's environment sets; tudelft/AutoGDM), each
# with where it was read, so that a generated set can be put beside the ten AutoGDM published
# (scripts/autogdm_2021_compare.sh). Differences kept on purpose are named in docs/benchmark.md
# ("An autogdm-2021 set beside AutoGDM's").
envgen:
  preset: classic
  size: 10x10     # runtime/settings.py: size_x = 10, size_y = 10
  cell: 0.1       # GADEN's cell in every published set (CellSizes_XYZ 0.1)
  height: 2.0     # runtime/settings.py: height = 2
case:
  # The CFD template's inlet: surfaceNormalFixedValue, refValue uniform 3 (m/s). In OpenFOAM a
  # positive refValue points out of the domain, so AutoGDM's "inlet" draws air out at 3 m/s and
  # its "outlet" (zeroGradient) lets it in: the same speed through the same pair, the roles of
  # the two patches swapped, which a randomly drawn pair makes equivalent here.
  inlet_speed: 3.0
solve:
  # runtime/main.py runs pimpleFoam on the case and exports its last time step; the template's
  # controlDict ends at 0.1 s: the flow of the first tenth of a second after a start from rest.
  solver: pimpleFoam
  end_time: 0.1
  wind_dt: 0.1
disperse:
  # GADEN's settings in AutoGDM's environment launch files: 70 s at dt 0.1 s, 100 filaments/s,
  # 100 ppm at a filament's centre, sigma0 10 cm, gamma 10 cm^2/s, noise 0.02 (our diffusivity
  # 0.002 m^2/s), frames every 1 s; source at 0.5 m (runtime/settings.py: source_height = 0.5).
  sim_time: 70
  dt: 0.1
  filaments_per_s: 100
  ppm0: 100
  sigma0_cm: 10
  gamma_cm2_per_s: 10
  diffusivity: 0.002
  save_dt: 1
  source_height: 0.5
