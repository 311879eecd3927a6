#!/usr/bin/env bash
# Installs the Debian 12 packages topovox needs to build, test and benchmark.
# Idempotent: only packages that are not installed yet are fetched.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config clang-format clang libclang-rt-14-dev
  libembree-dev libtbb-dev
  libassimp-dev libopenvdb-dev libboost-iostreams-dev nlohmann-json3-dev
  libopenimageio-dev
  libtinyxml2-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto libssl-dev
  python3 python3-grpcio python3-protobuf python3-yaml
  libgtest-dev libgmock-dev libbenchmark-dev
  libtinyobjloader-dev libtinygltf-dev  # bench/import.sh's baselines only (the build does not use them)
  libcgal-demo
  assimp-testmodels  # textured models (glTF2 BoxTextured, TextureTransformTest, OBJ, Collada duck) of the attribute tests
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
