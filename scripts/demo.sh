#!/usr/bin/env bash
# The first command of the README: installs what is missing, builds, and voxelizes a real mesh
# (the Stanford bunny from Debian's libcgal-demo) into every output format.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
# The tools only (as the Docker image builds them): the tests and benchmarks are test.sh's, which
# builds them in build-ci.
./scripts/build.sh build -DTOPOVOX_BUILD_TESTS=OFF -DTOPOVOX_BUILD_BENCH=OFF
mkdir -p out
tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C out --strip-components=2 data/meshes/bunny00.off
./build/client/topovox voxelize out/bunny00.off --resolution 256 --target crosshair \
  -o out/bunny.vdb -o out/bunny.binvox -o out/bunny.vox -o out/bunny.ply -o out/bunny.ijk \
  -o out/bunny.png
./build/client/topovox verify out/bunny00.off out/bunny.ijk --target crosshair
# Voxels that carry colour: the textured Collada duck of Debian's assimp-testmodels, its colours
# from its texture (README "Attributes").
./build/client/topovox voxelize /usr/share/assimp/models/Collada/duck.dae --resolution 256 \
  --attributes color,material,normal -o out/duck.vox -o out/duck.ply -o out/duck.png
echo
echo "demo: the voxelized bunny is in $(pwd)/out/ (bunny.vdb .binvox .vox .ply .ijk, picture bunny.png)"
echo "demo: the coloured duck is out/duck.vox (MagicaVoxel), out/duck.ply, picture out/duck.png"
