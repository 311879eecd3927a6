#!/usr/bin/python3
"""A small Python client of topovox-server: voxelizes an OFF mesh and decodes the brick chunks.

Proof that the wire format (proto/topovox/v1/voxelizer.proto) is usable without our C++. It needs
Debian's python3-grpcio and python3-protobuf, and the stubs generated from the proto (the build
puts them in build/python: `protoc --python_out --grpc_python_out`), found with --stubs DIR or on
PYTHONPATH.

  topovox_client.py --server 127.0.0.1:50051 mesh.off --resolution 128 --target crosshair \\
      -o out.ijk [--attributes material,normal] [--tls-ca ca.pem]

The OFF file is read by the C++ reader's rules (load_off): the same variants are accepted and the
same refused (exit 2). The .ijk output is the same text the C++ writer makes (header with %.17g
numbers, then "i j k" per voxel sorted by k, then j, then i), so the two can be compared byte for
byte. With --attributes (any of color, material, normal, primitive) each voxel's values are decoded
from the chunk's attribute arrays (BrickChunk in voxelizer.proto) and written as extra columns
after "i j k", named by a "# columns" header line: color as "r g b a" (0..255, sRGB), material,
normal as "nx ny nz" (the shortest decimal that reads back as the float32, as std::to_chars writes
it), primitive as "geometry primitive" (-1: none; indices as int32), byte for byte the C++ file.

TLS as the C++ clients: --tls-ca verifies the server against a CA (without it, plaintext),
--tls-cert/--tls-key present a client certificate (mutual TLS), --tls-server-name checks the
certificate for another name than the host of --server. --token-file FILE (the file holds the
token; default: the environment's TOPOVOX_TOKEN) sends `authorization: Bearer TOKEN` with every
call, for a server started with --token-file.
"""

import argparse
import hashlib
import math
import os
import re
import struct
import sys
from fractions import Fraction

UPLOAD_THRESHOLD = 1 << 20  # scenes bigger than this go by id (UploadScene)
UPLOAD_PIECE = 1 << 20


class OffError(ValueError):
    """A refused OFF file; the message names the file (and the line, as the C++ reader does)."""


# The OFF rules of the C++ reader (core/io/src/import_off.cpp), the same variants accepted and the
# same refused: one line per vertex and per face, '#' comments and blank lines anywhere, an
# optional [ST][C][N]OFF keyword (with the counts on its line or the next), the counts line
# 'vertices faces [edges]', extra columns after x y z and after a face's indices (normals,
# colours) ignored, faces fan-triangulated (fewer than 3 indices: skipped), and numbers spelled as
# std::from_chars takes them.
_SPACE = re.compile(r"[ \t\r\v\f]+")
_FLOAT = re.compile(r"\+?-?(?:inf(?:inity)?|nan(?:\([0-9A-Za-z_]*\))?|"
                    r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?)", re.IGNORECASE)
_UINT = re.compile(r"[0-9]+")


def _float32(token):
    """The float std::from_chars reads from token, or None (not a number, out of float range)."""
    if not _FLOAT.fullmatch(token):
        return None
    value = float(token.lstrip("+"))
    if math.isnan(value) or math.isinf(value):
        return value
    try:
        rounded = struct.unpack("<f", struct.pack("<f", value))[0]
    except OverflowError:  # rounds beyond the largest float
        return None
    digits = token.lower().split("e", 1)[0]
    if rounded == 0 and any(c in "123456789" for c in digits):
        return None  # a nonzero number that underflows a float
    return rounded


def _uint(token, limit):
    """The integer in token if it is digits only and at most limit, else None."""
    if not _UINT.fullmatch(token):
        return None
    value = int(token)
    return value if value <= limit else None


def load_off(path):
    """Reads an ASCII OFF file: flat float positions and fan-triangulated faces."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        raise OffError(f"{path}: cannot open for reading") from None
    size = len(data)
    lines = []  # (line number, the words of a line that is not blank once its comment is cut)
    for number, raw in enumerate(data.decode("latin-1").split("\n"), 1):
        words = [w for w in _SPACE.split(raw.split("#", 1)[0]) if w]
        if words:
            lines.append((number, words))
    if not lines:
        raise OffError(f"{path}: empty file, expected an OFF header")
    cursor = iter(lines)

    def fail(line, message):
        raise OffError(f"{path}:{line}: {message}")

    line, words = next(cursor)
    keyword = words[0]
    if len(keyword) >= 3 and keyword.endswith("OFF"):
        prefix = keyword[:-3]
        if any(c in "4n" for c in prefix):
            fail(line, f"'{keyword}' is not a 3D OFF file")
        if any(c not in "STCN" for c in prefix):
            fail(line, f"unknown OFF header keyword '{keyword}'")
        words = words[1:]
        if not words:
            line, words = next(cursor, (None, None))
            if words is None:
                raise OffError(f"{path}: file ends before the vertex count")
        if words[0] == "BINARY":
            fail(line, "binary OFF is not supported")
    counts = [_uint(w, (1 << 64) - 1) for w in words]
    if len(counts) not in (2, 3) or None in counts:
        fail(line, "expected the counts 'vertices faces [edges]'")
    nv, nf = counts[0], counts[1]
    # Refused before anything is read, as the C++ reader does: every vertex line takes at least 6
    # bytes and every face line 2.
    if nv > 0xFFFFFFFF or nv > size or nf > size or nv * 6 + nf * 2 > size + 8:
        fail(line, f"the counts ({nv} vertices, {nf} faces) do not fit in the file's {size} bytes")

    positions = []
    for v in range(nv):
        line, words = next(cursor, (None, None))
        if words is None:
            raise OffError(f"{path}: file ends after {v} of {nv} vertices")
        xyz = [_float32(w) for w in words[:3]]
        if len(xyz) < 3 or None in xyz:
            fail(line, f"expected vertex {v} as 'x y z'")
        positions.extend(xyz)
    triangles = []
    for f in range(nf):
        line, words = next(cursor, (None, None))
        if words is None:
            raise OffError(f"{path}: file ends after {f} of {nf} faces")
        n = _uint(words[0], 0xFFFFFFFF)
        if not n:
            fail(line, f"expected face {f} as 'n i1 .. in'")
        indices = []
        for c in range(n):
            index = _uint(words[1 + c], 0xFFFFFFFF) if 1 + c < len(words) else None
            if index is None:
                fail(line, f"face {f} has fewer than its {n} indices")
            if index >= nv:
                fail(line, f"face {f} index {index} is not below the {nv} vertices")
            indices.append(index)
        for c in range(2, n):  # a colour may follow the indices; it is ignored
            triangles.extend((indices[0], indices[c - 1], indices[c]))
    # What the C++ mesh validation refuses next (a NaN or infinite vertex, a mesh of no triangle).
    for i, p in enumerate(positions):
        if not math.isfinite(p):
            raise OffError(f"{path}: vertex {i // 3} is not finite")
    if not triangles:
        raise OffError(f"{path}: the mesh has no triangles")
    return positions, triangles


# Attribute name -> (the proto's Attribute value, its .ijk columns, its BrickChunk arrays as
# (field, values per voxel, struct format of one value)). The uint32 indices are read as int32, as
# the C++ writer prints them (kNoIndex: -1).
ATTRIBUTES = {
    "color": (1, ("r", "g", "b", "a"), (("colors", 4, "B"),)),
    "material": (2, ("material",), (("materials", 1, "i"),)),
    "normal": (3, ("nx", "ny", "nz"), (("normals", 3, "f"),)),
    "primitive": (4, ("geometry", "primitive"), (("geometries", 1, "i"), ("primitives", 1, "i"))),
}


def parse_attributes(text):
    """'color,normal' -> ["color", "normal"] in the canonical order; ValueError names a bad word."""
    words = [w for w in text.split(",") if w] if text != "none" else []
    for w in words:
        if w not in ATTRIBUTES:
            raise ValueError(f"--attributes: unknown attribute '{w}' (color, material, normal, "
                             "primitive)")
        if words.count(w) > 1:
            raise ValueError(f"--attributes: '{w}' is repeated")
    return [name for name in ATTRIBUTES if name in words]


def decode_attributes(chunk, names):
    """The values of each set voxel of a BrickChunk, in decode_chunk's order: one tuple per voxel
    of the columns of `names` (ATTRIBUTES order), all little-endian. ValueError for an array that
    does not hold exactly one entry per set voxel."""
    words = struct.unpack(f"<{len(chunk.masks) // 8}Q", chunk.masks)
    voxels = sum(bin(w).count("1") for w in words)
    columns = []
    for name in names:
        for field, per, fmt in ATTRIBUTES[name][2]:
            data = getattr(chunk, field)
            if len(data) != struct.calcsize(f"<{per}{fmt}") * voxels:
                raise ValueError(f"chunk.{field}: {len(data)} bytes for {voxels} set voxels")
            values = struct.unpack(f"<{per * voxels}{fmt}", data)
            columns.append([values[per * v:per * v + per] for v in range(voxels)])
    return [sum((c[v] for c in columns), ()) for v in range(voxels)]


def _float32_bits(value):
    return struct.unpack("<I", struct.pack("<f", value))[0]


def _from_float32_bits(bits):
    return struct.unpack("<f", struct.pack("<I", bits))[0]


def _shortest_float32_digits(value):
    """(digits, exponent) of the shortest decimal digits * 10**exponent that reads back as the
    float32 `value` (finite, > 0), the one nearest to it among the shortest, as std::to_chars
    picks it. Exact: the decimal must lie in the float32's rounding interval (ends included when
    the float's significand is even, as round-half-even reads them back)."""
    exact = Fraction(value)
    bits = _float32_bits(value)
    below = Fraction(_from_float32_bits(bits - 1)) if bits > 1 else Fraction(0)
    above = Fraction(_from_float32_bits(bits + 1)) if bits < 0x7F7FFFFF else \
        exact + (exact - Fraction(_from_float32_bits(bits - 1)))
    low, high = (below + exact) / 2, (exact + above) / 2
    inclusive = bits % 2 == 0

    def reads_back(d):
        return low <= d <= high if inclusive else low < d < high

    for precision in range(1, 10):
        mantissa, exponent = ("%.*e" % (precision - 1, value)).split("e")
        scale = int(exponent) - (precision - 1)
        nearest = int(mantissa.replace(".", ""))
        unit = Fraction(10) ** scale
        fits = [m for m in (nearest - 1, nearest, nearest + 1)
                if m > 0 and reads_back(m * unit)]
        if fits:
            m = min(fits, key=lambda c: (abs(c * unit - exact), c % 2))
            while m % 10 == 0:
                m //= 10
                scale += 1
            return str(m), scale
    raise AssertionError(f"no decimal of at most 9 digits reads back as {value!r}")


def format_float32(value):
    """A float32 as std::to_chars(float) writes it (the C++ .ijk writer): the shortest decimal that
    reads back exactly, in fixed or exponent form (%e's: at least two exponent digits), whichever
    is shorter, fixed on a tie; an integral value in fixed form with its exact digits (libstdc++,
    as printf("%.0f") does)."""
    if math.isnan(value):
        return "-nan" if math.copysign(1, value) < 0 else "nan"
    sign = "-" if math.copysign(1, value) < 0 else ""
    value = abs(value)
    if math.isinf(value):
        return sign + "inf"
    if value == 0:
        return sign + "0"
    digits, scale = _shortest_float32_digits(value)
    n = len(digits)
    if scale >= 0:  # an integer: libstdc++ writes its exact digits, not the shortest padded
        fixed = str(int(value))
    elif -scale < n:
        fixed = digits[:n + scale] + "." + digits[n + scale:]
    else:
        fixed = "0." + "0" * (-scale - n) + digits
    power = scale + n - 1
    scientific = digits[0] + ("." + digits[1:] if n > 1 else "") + "e" + \
        ("-" if power < 0 else "+") + "%02d" % abs(power)
    return sign + (fixed if len(fixed) <= len(scientific) else scientific)


def format_value(value):
    """One .ijk column as the C++ writer prints it: floats (normals) in std::to_chars' shortest
    form, integers in decimal."""
    return format_float32(value) if isinstance(value, float) else str(value)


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


def read_pem(flag, path):
    """The file's bytes; ValueError naming the flag when it cannot be read or holds no PEM."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise ValueError(f"{flag} {path}: cannot read it ({e.strerror})") from None
    if b"-----BEGIN " not in data:
        raise ValueError(f"{flag} {path}: not a PEM file")
    return data


def tls_credentials(args):
    """(credentials, channel options) for the --tls-* flags; credentials None: plaintext."""
    if bool(args.tls_cert) != bool(args.tls_key):
        raise ValueError("--tls-cert and --tls-key go together (the client's certificate and key)")
    if not args.tls_ca:
        if args.tls_cert or args.tls_server_name:
            raise ValueError("--tls-cert/--tls-server-name: only with --tls-ca")
        return None, []
    ca = read_pem("--tls-ca", args.tls_ca)
    cert = read_pem("--tls-cert", args.tls_cert) if args.tls_cert else None
    key = read_pem("--tls-key", args.tls_key) if args.tls_key else None
    options = [("grpc.ssl_target_name_override", args.tls_server_name)] if args.tls_server_name \
        else []
    return (ca, key, cert), options


def load_token(path):
    """The bearer token of --token-file (else TOPOVOX_TOKEN, else None); never printed."""
    source = "TOPOVOX_TOKEN"
    if path:
        source = f"--token-file {path}"
        try:
            with open(path, "rb") as f:
                token = f.read().decode("ascii", "replace")
        except OSError as e:
            raise ValueError(f"{source}: cannot read it ({e.strerror})") from None
    elif "TOPOVOX_TOKEN" in os.environ:
        token = os.environ["TOPOVOX_TOKEN"]
    else:
        return None
    token = token.strip(" \t\r\n")
    if not token:
        raise ValueError(f"{source}: holds no token")
    if any(c <= " " or c > "~" for c in token) or len(token) > 4096:
        raise ValueError(f"{source}: the token may only hold printable ASCII without spaces")
    return token


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", help="an ASCII .off mesh")
    ap.add_argument("--server", required=True, help="HOST:PORT of topovox-server")
    ap.add_argument("--resolution", type=int, default=256)
    ap.add_argument("--target", default="crosshair")
    ap.add_argument("--upload", action="store_true", help="always send the scene by id")
    ap.add_argument("--attributes", default="",
                    help="color,material,normal,primitive (any subset): extra .ijk columns")
    ap.add_argument("--stubs", help="directory of the generated topovox/v1/*_pb2*.py")
    ap.add_argument("-o", "--output", required=True, help="an .ijk file")
    ap.add_argument("--tls-ca", help="TLS: verify the server against this CA (PEM)")
    ap.add_argument("--tls-cert", help="mutual TLS: the client's certificate (PEM)")
    ap.add_argument("--tls-key", help="mutual TLS: the client's private key (PEM)")
    ap.add_argument("--tls-server-name", help="TLS: the name checked in the server's certificate")
    ap.add_argument("--token-file", help="the bearer token (default: TOPOVOX_TOKEN, else none)")
    args = ap.parse_args(argv)
    try:
        tls, tls_options = tls_credentials(args)
        token = load_token(args.token_file)
        attributes = parse_attributes(args.attributes)
        positions, triangles = load_off(args.mesh)
    except (OffError, ValueError) as e:  # bad input: exit 2, as the C++ client
        print(f"topovox_client: {e}", file=sys.stderr)
        return 2
    if args.stubs:
        sys.path.insert(0, args.stubs)
    import grpc  # noqa: E402 (after the stubs directory is known)
    from topovox.v1 import scene_pb2, voxelizer_pb2, voxelizer_pb2_grpc  # noqa: E402

    scene = scene_pb2.Scene()
    mesh = scene.meshes.add()
    mesh.name = args.mesh.rsplit("/", 1)[-1]
    mesh.positions.extend(positions)  # rounded to float32 by the message, as the C++ reader does
    mesh.triangles.extend(triangles)

    # The C++ clients' retry policy (client/rpc/src/rpc.cpp): a call that ends UNAVAILABLE before
    # any response (a GOAWAY race at the server's connection age, a draining replica) is repeated.
    retry = ('{"methodConfig": [{"name": [{"service": "topovox.v1.Voxelizer"}], "retryPolicy": '
             '{"maxAttempts": 3, "initialBackoff": "0.05s", "maxBackoff": "0.5s", '
             '"backoffMultiplier": 2, "retryableStatusCodes": ["UNAVAILABLE"]}}]}')
    options = [("grpc.max_receive_message_length", 64 << 20),
               ("grpc.max_send_message_length", 64 << 20),
               ("grpc.service_config", retry)] + tls_options
    if tls:
        credentials = grpc.ssl_channel_credentials(
            root_certificates=tls[0], private_key=tls[1], certificate_chain=tls[2])
        channel = grpc.secure_channel(args.server, credentials, options=options)
    else:
        channel = grpc.insecure_channel(args.server, options=options)
    stub = voxelizer_pb2_grpc.VoxelizerStub(channel)
    # Metadata per call rather than call credentials, which grpc sends over TLS only.
    metadata = [("authorization", "Bearer " + token)] if token else None

    request = voxelizer_pb2.VoxelizeRequest(target=args.target)
    request.grid.resolution = args.resolution
    request.options.attributes.extend(ATTRIBUTES[name][0] for name in attributes)
    scene_bytes = scene.SerializeToString()
    header = None
    voxels = []
    open_tile = None
    summary = None
    try:
        if args.upload or len(scene_bytes) > UPLOAD_THRESHOLD:
            pieces = (voxelizer_pb2.UploadSceneRequest(scene_part=scene_bytes[i:i + UPLOAD_PIECE])
                      for i in range(0, len(scene_bytes), UPLOAD_PIECE))
            reply = stub.UploadScene(pieces, metadata=metadata)
            assert reply.scene_id == "sha256:" + hashlib.sha256(scene_bytes).hexdigest()
            request.scene_id = reply.scene_id
        else:
            request.scene.CopyFrom(scene)
        for message in stub.Voxelize(request, metadata=metadata):
            kind = message.WhichOneof("kind")
            if kind == "header":
                header = message.header
            elif kind == "chunk":
                chunk = message.chunk
                tile = tuple(chunk.tile)
                if open_tile is not None and open_tile != tile:
                    raise RuntimeError("chunks of two tiles interleave")
                open_tile = None if chunk.tile_done else tile
                ijk = list(decode_chunk(chunk))
                values = decode_attributes(chunk, attributes) if attributes else [()] * len(ijk)
                voxels.extend(v + a for v, a in zip(ijk, values))
            elif kind == "summary":
                summary = message.summary
    except grpc.RpcError as e:
        print(f"topovox_client: {e.code().name}: {e.details()}", file=sys.stderr)
        return 2
    except ValueError as e:  # a chunk whose arrays do not match its masks
        print(f"topovox_client: the server's stream is malformed: {e}", file=sys.stderr)
        return 4
    if header is None or summary is None:
        print("topovox_client: the stream had no header or no summary", file=sys.stderr)
        return 4
    if len(voxels) != summary.voxels:
        print(f"topovox_client: decoded {len(voxels)} voxels, summary says {summary.voxels}",
              file=sys.stderr)
        return 4
    voxels.sort(key=lambda v: (v[2], v[1], v[0]))  # the canonical order: k, then j, then i
    g = header.grid
    with open(args.output, "w", encoding="ascii") as out:
        out.write("# origin %.17g %.17g %.17g\n# voxel_size %.17g\n# dims %d %d %d\n" % (
            g.origin.x, g.origin.y, g.origin.z, g.voxel_size, g.dims[0], g.dims[1], g.dims[2]))
        if attributes:
            names = ["i", "j", "k"] + [c for name in attributes for c in ATTRIBUTES[name][1]]
            out.write("# columns " + " ".join(names) + "\n")
        out.writelines(" ".join(format_value(x) for x in v) + "\n" for v in voxels)
    print(f"topovox_client: {summary.voxels} voxels in {summary.bricks} bricks, grid "
          f"{g.dims[0]}x{g.dims[1]}x{g.dims[2]}, target {header.target}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
