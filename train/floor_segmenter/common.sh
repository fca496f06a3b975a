# Sourced by run.sh (`make train`) and cross_validate.sh (`make train-cv`) with the build
# folder as $1: sets root, data, frames, randomized, plain and python, and renders the frames
# once into $frames (a folder with its `done` marker is kept), 500 each in the tune worlds:
# randomized frames of tune seeds 1-3 (seedN; the shipped model's) and plain navigator frames
# of tune seed 4 (plain4; a variant of `make train-cv`).
build=${1:-build}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
data="$root/../shared/data"
frames="$build/train_data/sim"
python=${FLOORNAV_TRAIN_PYTHON:-/usr/bin/python3}

cmake --build "$build" --target floornav_sim_frames
# render NAME SEED [--plain]
render() {
  local out="$frames/$1"
  if [ ! -f "$out/done" ]; then
    rm -rf "$out"
    "$build/bin/floornav_sim_frames" --seed "$2" --frames 500 --out "$out" ${3:-} \
      --world office --world "$data/maps/willow_garage/willow-full-0.05.yaml" \
      --world "$data/maps/derived_intel/intel.yaml" --world "$data/maps/derived_aces/aces.yaml"
    touch "$out/done"
  fi
}
render seed1 1
render seed2 2
render seed3 3
render plain4 4 --plain
randomized=("$frames/seed1" "$frames/seed2" "$frames/seed3")
plain=("$frames/plain4")
