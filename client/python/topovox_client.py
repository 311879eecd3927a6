#!/usr/bin/python3
"""A small Python client of topovox-server: voxelizes an OFF mesh and decodes the brick chunks.

Proof that the wire format (proto/topovox/v1/voxelizer.proto) is usable without our C++. It needs
Debian's python3-grpcio and python3-protobuf, and the stubs generated from the proto (the build
puts them in build/python: `protoc --python_out --grpc_python_out`), found with --stubs DIR or on
PYTHONPATH.

  topovox_client.py --server 127.0.0.1:50051 mesh.off --resolution 128 --target crosshair \\
      -o out.ijk

The .ijk output is the same text the C++ writer makes (header with %.17g numbers, then "i j k"
per voxel in the stream's order), so the two can be compared byte for byte.
"""

import argparse
import hashlib
import struct
import sys

UPLOAD_THRESHOLD = 1 << 20  # scenes bigger than this go by id (UploadScene)
UPLOAD_PIECE = 1 << 20


def load_off(path):
    """Reads an ASCII OFF file: flat float positions and fan-triangulated faces."""
    with open(path, "r", encoding="ascii") as f:
        tokens = []
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                tokens.extend(line.split())
    if not tokens or not tokens[0].endswith("OFF"):
        raise ValueError(f"{path}: not an OFF file")
    pos = 1
    nv, nf = int(tokens[pos]), int(tokens[pos + 1])
    pos += 3
    positions = []
    for _ in range(nv):
        positions.extend(float(t) for t in tokens[pos:pos + 3])
        pos += 3
    triangles = []
    for _ in range(nf):
        n = int(tokens[pos])
        idx = [int(t) for t in tokens[pos + 1:pos + 1 + n]]
        pos += 1 + n
        for c in range(2, n):
            triangles.extend((idx[0], idx[c - 1], idx[c]))
    return positions, triangles


def decode_chunk(chunk):
    """Yields (i, j, k) for every voxel of a BrickChunk, bricks in order, voxels z-y-x."""
    coords = chunk.brick_coords
    masks = chunk.masks
    for b in range(len(coords) // 3):
        bx, by, bz = coords[3 * b], coords[3 * b + 1], coords[3 * b + 2]
        words = struct.unpack_from("<8Q", masks, 64 * b)
        for lz, word in enumerate(words):
            while word:
                low = word & -word
                bit = low.bit_length() - 1
                word ^= low
                yield 8 * bx + (bit & 7), 8 * by + (bit >> 3), 8 * bz + lz


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", help="an ASCII .off mesh")
    ap.add_argument("--server", required=True, help="HOST:PORT of topovox-server")
    ap.add_argument("--resolution", type=int, default=256)
    ap.add_argument("--target", default="crosshair")
    ap.add_argument("--upload", action="store_true", help="always send the scene by id")
    ap.add_argument("--stubs", help="directory of the generated topovox/v1/*_pb2*.py")
    ap.add_argument("-o", "--output", required=True, help="an .ijk file")
    args = ap.parse_args(argv)
    if args.stubs:
        sys.path.insert(0, args.stubs)
    import grpc  # noqa: E402 (after the stubs directory is known)
    from topovox.v1 import scene_pb2, voxelizer_pb2, voxelizer_pb2_grpc  # noqa: E402

    positions, triangles = load_off(args.mesh)
    scene = scene_pb2.Scene()
    mesh = scene.meshes.add()
    mesh.name = args.mesh.rsplit("/", 1)[-1]
    mesh.positions.extend(positions)  # rounded to float32 by the message, as the C++ reader does
    mesh.triangles.extend(triangles)

    channel = grpc.insecure_channel(args.server, options=[
        ("grpc.max_receive_message_length", 64 << 20),
        ("grpc.max_send_message_length", 64 << 20)])
    stub = voxelizer_pb2_grpc.VoxelizerStub(channel)

    request = voxelizer_pb2.VoxelizeRequest(target=args.target)
    request.grid.resolution = args.resolution
    scene_bytes = scene.SerializeToString()
    if args.upload or len(scene_bytes) > UPLOAD_THRESHOLD:
        pieces = (voxelizer_pb2.UploadSceneRequest(scene_part=scene_bytes[i:i + UPLOAD_PIECE])
                  for i in range(0, len(scene_bytes), UPLOAD_PIECE))
        reply = stub.UploadScene(pieces)
        assert reply.scene_id == "sha256:" + hashlib.sha256(scene_bytes).hexdigest()
        request.scene_id = reply.scene_id
    else:
        request.scene.CopyFrom(scene)

    header = None
    lines = []
    open_tile = None
    summary = None
    try:
        for message in stub.Voxelize(request):
            kind = message.WhichOneof("kind")
            if kind == "header":
                header = message.header
            elif kind == "chunk":
                chunk = message.chunk
                tile = tuple(chunk.tile)
                if open_tile is not None and open_tile != tile:
                    raise RuntimeError("chunks of two tiles interleave")
                open_tile = None if chunk.tile_done else tile
                lines.extend(f"{i} {j} {k}\n" for i, j, k in decode_chunk(chunk))
            elif kind == "summary":
                summary = message.summary
    except grpc.RpcError as e:
        print(f"topovox_client: {e.code().name}: {e.details()}", file=sys.stderr)
        return 2
    if header is None or summary is None:
        print("topovox_client: the stream had no header or no summary", file=sys.stderr)
        return 4
    if len(lines) != summary.voxels:
        print(f"topovox_client: decoded {len(lines)} voxels, summary says {summary.voxels}",
              file=sys.stderr)
        return 4
    g = header.grid
    with open(args.output, "w", encoding="ascii") as out:
        out.write("# origin %.17g %.17g %.17g\n# voxel_size %.17g\n# dims %d %d %d\n" % (
            g.origin.x, g.origin.y, g.origin.z, g.voxel_size, g.dims[0], g.dims[1], g.dims[2]))
        out.writelines(lines)
    print(f"topovox_client: {summary.voxels} voxels in {summary.bricks} bricks, grid "
          f"{g.dims[0]}x{g.dims[1]}x{g.dims[2]}, target {header.target}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
