// Meshes for tests: procedural closed shapes, the real meshes of libcgal-demo, random poses.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "topovox/geometry.h"
#include "topovox/grid.h"
#include "topovox/scene.h"

namespace topovox::test {

// Unit sphere (radius r, centre c) as a closed UV-sphere of triangles.
Mesh make_sphere(double r, Vec3d c, int slices = 48, int stacks = 24);
// Torus around z: major radius R, minor radius r.
Mesh make_torus(double R, double r, Vec3d c, int major_segments = 64, int minor_segments = 32);
// Axis-aligned box [lo, hi] of 12 triangles, outward facing.
Mesh make_box(Vec3d lo, Vec3d hi);
// Octahedron |x-c|+|y-c|+|z-c| = r of 8 triangles.
Mesh make_octahedron(double r, Vec3d c);
// One triangle a, b, c (coordinates rounded to float), named "triangle".
Mesh make_triangle(Vec3d a, Vec3d b, Vec3d c);
// A planar quad (two triangles) through `centre` with normal n, half-size h.
Mesh make_plane(Vec3d centre, Vec3d normal, double half_size);

// Real meshes from Debian's libcgal-demo: "bunny00", "fandisk", "elephant", "femur".
std::string testdata_path(const std::string& file);
Mesh load_cgal_mesh(const std::string& name);

// Rotates mesh by a random rotation and scales/translates it by random sub-voxel amounts.
void random_pose(Mesh& mesh, std::mt19937& rng);
// Applies a fixed rotation (Euler angles in radians) about the mesh's bounds centre.
void rotate(Mesh& mesh, double ax, double ay, double az);

// Merges several meshes into one.
Mesh merge(const std::vector<Mesh>& parts);

// The grid whose lattice space is world space: origin 0, voxel size 1, n voxels per axis (or
// nx x ny x nz).
Grid unit_grid(int64_t n);
Grid unit_grid(int64_t nx, int64_t ny, int64_t nz);

// A grid spanning `resolution` voxels along the longest side of the mesh's (or scene's) bounds,
// `padding` voxels on every side.
Grid grid_for(const Mesh& mesh, int resolution, int padding = 2);
Grid grid_for(const Scene& scene, int resolution, int padding = 2);

}  // namespace topovox::test
