#!/usr/bin/env bash
# Installs what innermouth needs on Debian 12 (only what is missing, so it is
# idempotent), then configures and builds into build/. Run as root.
#   bash tools/setup.sh            # install + build (Release)
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(
  cmake ninja-build g++ pkg-config
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools
  glslc spirv-tools
  libglm-dev libopencv-dev libeigen3-dev nlohmann-json3-dev libcli11-dev
  libtinygltf-dev libopenimageio-dev openimageio-tools
  libgtest-dev libgmock-dev
  libdlib19.1 libdlib-data libdlib-dev libblas-dev liblapack-dev
  libxxhash-dev
  libpng-dev  # quiet libpng error handlers under OpenCV (src/core/image.cpp)
  flite1-dev pocketsphinx-testdata libpocketsphinx-dev pocketsphinx-en-us
  libavformat-dev libavcodec-dev libavutil-dev libswscale-dev libswresample-dev ffmpeg
  opencv-doc  # examples/data/Megamind.avi: a real video with speech (tests/test_video_decode.cpp)
  slurm-wlm munge  # tests/test_farm.cpp starts its own Slurm (tests/farm/slurm_local.sh)
  time  # /usr/bin/time: peak memory of refused inputs (tests/test_malformed.cpp, tests/test_corpus.cpp)
  clang libclang-rt-14-dev  # the sanitizer tree and the libFuzzer harnesses (tools/fuzz.sh, docs/reliability.md)
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The Khronos glTF validator (npm package gltf-validator, pinned) checks the
# synthetic speaker's animation in the tests: tools/gltf_validate.mjs.
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "setup: installing nodejs npm"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends nodejs npm
fi
GLTF_VALIDATOR_VERSION=2.0.0-dev.3.10
if ! grep -qs "\"version\": \"$GLTF_VALIDATOR_VERSION\"" build/npm/node_modules/gltf-validator/package.json; then
  echo "setup: npm install gltf-validator@$GLTF_VALIDATOR_VERSION into build/npm"
  mkdir -p build/npm
  npm install --prefix build/npm --no-save --no-audit --no-fund --loglevel=error \
    "gltf-validator@$GLTF_VALIDATOR_VERSION" > build/npm.log 2>&1 || { cat build/npm.log; exit 1; }
fi

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j "$(nproc)" >> build.log 2>&1 || { tail -50 build.log; exit 1; }
echo "setup: built build/innermouth, build/innermouth-bench, build/innermouth-tests"
