#!/bin/bash
# The late-season runs of papers/late-season.md: each generated 12 m row
# without obstacles (early season) and with two crop-row strips 0.1 m and
# 0.2 m wide (late season), 50 samples each, RHTP and Naive-CAPM.
# Run from the repository root after `cargo build --release`:
#   papers/results/late-season/run.sh
set -e
bin=${RHTP:-target/release/rhtp}
out=papers/results/late-season
scenes=$(mktemp -d)
for d in 1 2 3 4 5 7; do
  $bin generate-field --length 12 --density $d --seed 1 -o $scenes/early-d$d.rhtp
  for w in 0.1 0.2; do
    $bin generate-field --length 12 --density $d --seed 1 --crop-strips 2 --strip-width $w -o $scenes/late-w$w-d$d.rhtp
  done
  for name in early-d$d late-w0.1-d$d late-w0.2-d$d; do
    $bin field $scenes/$name.rhtp --samples 50 --seed 1 --threads 1 --json > $out/$name.json
  done
done
rm -r $scenes
