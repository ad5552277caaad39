#!/bin/bash
# Issue 6/7 experiments, run on a quiet machine.
set -x
B=/work/main/build/bin
cd /work/exp
# 1. evolve timing at the paper's settings: 10 generations, population 50, 10 of 16 environments
/usr/bin/time -f "evolve10 wall %e s" $B/autogdm evolve --dataset train --out timing/evolved.json --generations 10 --doping --quiet 2>&1 | tail -1
# 2. the paper's Table II: evolve without and with doping (400 generations), bench on held-out
/usr/bin/time -f "evolve400 nodoping wall %e s" $B/autogdm evolve --dataset train --out nodoping/evolved.json --generations 400 --quiet 2>&1 | tail -1
/usr/bin/time -f "evolve400 doping wall %e s" $B/autogdm evolve --dataset train --out doping/evolved.json --generations 400 --doping --quiet 2>&1 | tail -1
$B/autogdm bench --dataset test --controller manual=sniffy-bug:manual --controller paper-evolved=sniffy-bug:evolved \
  --controller evolved=sniffy-bug:nodoping/evolved.json --controller evolved-doping=sniffy-bug:doping/evolved.json \
  --controller random-walker --repeats 20 --bootstrap 100000 --out table2 --quiet
# 3. sniffy-bug evolved vs random-walker on the first 10 environments
$B/autogdm bench --dataset first10 --controller sniffy-bug:evolved --controller sniffy-bug:manual --controller random-walker \
  --controller pso --controller ecoli --controller dung-beetle --controller surge-cast --controller gradient \
  --repeats 10 --bootstrap 100000 --out first10-report --quiet
# 4. the same with the crash rule measured from wall centre lines (0.05 m from a 0.1 m wall's face)
$B/autogdm bench --dataset first10 --controller sniffy-bug:evolved --controller sniffy-bug:manual --controller random-walker \
  --controller pso --controller ecoli --controller dung-beetle --controller surge-cast --controller gradient \
  --repeats 10 --bootstrap 100000 --crash-laser 0.05 --out first10-crash005 --quiet
$B/autogdm bench --dataset test --controller manual=sniffy-bug:manual --controller paper-evolved=sniffy-bug:evolved \
  --controller evolved=sniffy-bug:nodoping/evolved.json --controller evolved-doping=sniffy-bug:doping/evolved.json \
  --controller random-walker --repeats 20 --bootstrap 100000 --crash-laser 0.05 --out table2-crash005 --quiet
# 5. issue 8: a default-preset dataset of 4 environments, 2 at a time (np 1 each)
rm -rf /work/exp/ds-default
/usr/bin/time -f "dataset4 jobs2 wall %e s" $B/autogdm dataset build --out /work/exp/ds-default --count 4 --seed 1 --jobs 2 --quiet
/usr/bin/time -f "verify wall %e s" $B/autogdm dataset verify /work/exp/ds-default
