// A JSON scene with every geometry kind the wire carries, shared by the service tests: analytic
// primitives (one sheared by its transform), 1D curves (the hair, forced to 1D although it is
// thicker than half a voxel, and a thin wire that auto-dimension makes 1D), a rope thinner than
// half a voxel forced to a tube (so the explicit dimensions differ from what auto would choose),
// a creased subdivision cube, and instances of a mesh file.
#pragma once

#include <string>

namespace topovox::test {

// The mesh file the scene's instances refer to ("tet.off", next to the scene file).
inline const char* kInstancedOff = R"(OFF
4 4 0
0 0 0
0.5 0 0
0 0.5 0
0 0 0.5
3 0 2 1
3 0 1 3
3 0 3 2
3 1 2 3
)";

inline const char* kMixedScene = R"({"geometry": [
  {"type": "sphere", "name": "ball", "radius": 0.45, "center": [0, 0, 0]},
  {"type": "torus", "major_radius": 0.5, "minor_radius": 0.12, "center": [1.4, 0, 0],
   "transform": [1, 0.3, 0, 0,  0, 1, 0.2, 0,  0, 0, 1.2, 0.1]},
  {"type": "capsule", "radius": 0.15, "length": 0.7, "center": [0, 1.3, 0],
   "transform": {"rotate": [40, 0, 30]}},
  {"type": "box", "size": [0.4, 0.5, 0.3], "center": [-1.3, 0, 0.2]},
  {"type": "disc", "radius": 0.3, "center": [-1.3, 1.2, 0], "normal": [0, 1, 1]},
  {"type": "curves", "name": "hair", "basis": "bezier", "dimension": 1,
   "points": [[-1.5, -1.2, -0.5, 0.03], [-1, -0.6, 0.4, 0.03], [-0.4, -1.4, 0.6, 0.03],
              [0.1, -1, 0.2, 0.03], [0.5, -0.7, -0.2, 0.03], [0.9, -1.5, 0.3, 0.03],
              [1.6, -1.1, 0.5, 0.03]]},
  {"type": "curves", "name": "wire", "basis": "linear",
   "points": [[-1.6, 1.6, -0.6, 0.0005], [0, 1.8, 0.6, 0.0005], [1.6, 1.5, -0.4, 0.0005]]},
  {"type": "curves", "name": "rope", "basis": "catmull-rom", "dimension": 2,
   "points": [[0.6, 0.4, -0.9, 0.016], [1, 0.9, -0.6, 0.018], [1.5, 0.6, -0.2, 0.016],
              [1.9, 1.2, 0.2, 0.015], [2.2, 0.8, 0.6, 0.016]]},
  {"type": "subdivision", "name": "cage", "level_per_voxel": 1.5, "boundary": "pin-corners",
   "positions": [[0, 0, 0], [0.6, 0, 0], [0.6, 0.6, 0], [0, 0.6, 0],
                 [0, 0, 0.6], [0.6, 0, 0.6], [0.6, 0.6, 0.6], [0, 0.6, 0.6]],
   "faces": [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]],
   "creases": [[0, 1, "inf"], [1, 2, 2.5]], "corners": [[6, "inf"]],
   "transform": {"translate": [-0.3, -0.3, -1.4], "rotate": [0, 0, 20]}},
  {"type": "instances", "name": "tets", "path": "tet.off",
   "transforms": [{"translate": [1.2, -0.4, 0.8]}, {"translate": [-0.8, 0.5, 0.9], "scale": 0.8},
                  [0, -1, 0, -0.2,  1, 0, 0, -0.6,  0, 0, 1, 0.9]]}
]})";

}  // namespace topovox::test
