# Sourced by run.sh (`make train`) and cross_validate.sh (`make train-cv`) with the build
# folder as $1: sets root, data, frames and python, and renders the training frames (tune seeds
# 1-3 in the tune worlds, 500 each) into $frames/seedN once (a folder with its `done` marker is
# kept).
build=${1:-build}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
data="$root/../shared/data"
frames="$build/train_data/sim"
python=${FLOORNAV_TRAIN_PYTHON:-/usr/bin/python3}

cmake --build "$build" --target floornav_sim_frames
for seed in 1 2 3; do
  out="$frames/seed$seed"
  if [ ! -f "$out/done" ]; then
    rm -rf "$out"
    "$build/bin/floornav_sim_frames" --seed "$seed" --frames 500 --out "$out" \
      --world office --world "$data/maps/willow_garage/willow-full-0.05.yaml" \
      --world "$data/maps/derived_intel/intel.yaml" --world "$data/maps/derived_aces/aces.yaml"
    touch "$out/done"
  fi
done
