#!/bin/sh
# Makes the RotorPy flight fixtures of tests/data/rotorpy/ (see its README.md).
# Usage: scripts/rotorpy_fixtures.sh PYTHON FLIGHT_SCRIPT WORK_DIR
#   PYTHON: a Python with rotorpy==3.0.0; FLIGHT_SCRIPT: ../shared/peer/rotorpy_flight.py;
#   WORK_DIR: where the whole flights go (about 5 MB each).
# Each fixture is rows t in [5.3, 8) s of one 8.5 s flight, byte for byte (header kept), gzip -9n.
# A flight whose WORK_DIR/NAME.truth.csv is there already is not flown again.
set -eu
python=$1 flight=$2 work=$3
out=$(dirname "$0")/../tests/data/rotorpy
mkdir -p "$work" "$out"
fly() {
    name=$1
    shift
    [ -f "$work/$name.truth.csv" ] || nice "$python" "$flight" "$work/$name" "$@" --duration 8.5
}
sky="--aero --wind 3 --turbulence 1 --gyro-noise 0.004 --gyro-bias 0.01 --vibration 0.002"
fly wind_fault $sky --rotor 2 --alpha 0.5 --onset 7 --seed 501 --path 0
fly wind_fault_free $sky --seed 502 --path 0
fly calm_fault --gyro-noise 0.005 --rotor 4 --alpha 0.3 --onset 7 --seed 503 --path 1
for name in wind_fault wind_fault_free calm_fault; do
    for kind in csv truth.csv; do
        awk -F, 'NR == 1 || ($1 >= 5.3 && $1 < 8)' "$work/$name.$kind" | gzip -9n > "$out/$name.$kind.gz.tmp"
        mv "$out/$name.$kind.gz.tmp" "$out/$name.$kind.gz"
    done
done
