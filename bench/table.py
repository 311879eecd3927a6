#!/usr/bin/python3
"""Turns the runs of bench/run.sh (manifest.tsv, meta.tsv, one stats JSON per run) into the
Markdown report: best-of-N times, the OpenVDB and short/long-ray ratios, and sanity checks.

usage: table.py RUNS_DIR OUT.md   (prints the report and writes it to OUT.md)
Standard library only: it runs under Debian's /usr/bin/python3.
"""
import json
import os
import sys
from collections import OrderedDict

EXPECTED_CROSSHAIR_1024 = 2.12e6  # bunny00 crosshair voxels at 1024 (DEBIAN-NOTES prototype)


class Config:
    """One benchmark configuration and its repetitions; times are the minimum over the
    successful runs (best of N), peak RSS the maximum."""

    def __init__(self, fields):
        self.id, self.mesh, res, self.target, self.engine, self.rays = fields[:6]
        self.resolution = int(res)
        self.runs = []  # (wall seconds, stats dict)
        self.failures = []  # exit statuses
        self.loads = []

    def add(self, fields):
        t0, t1, rc, load, path = float(fields[7]), float(fields[8]), int(fields[9]), fields[10], fields[11]
        self.loads.append(float(load))
        if rc != 0:
            self.failures.append(rc)
            return
        with open(path) as f:
            self.runs.append((t1 - t0, json.load(f)))

    @property
    def ok(self):
        return bool(self.runs)

    @property
    def skipped(self):
        return not self.runs and 124 in self.failures

    def best(self, key):
        return min(s[key] for _, s in self.runs)

    @property
    def wall(self):
        return min(w for w, _ in self.runs)

    @property
    def voxels(self):
        return self.runs[0][1]["voxels"]

    @property
    def voxel_counts_agree(self):
        return len({s["voxels"] for _, s in self.runs}) == 1

    @property
    def rss(self):
        return max(s["peak_rss_mib"] for _, s in self.runs)

    @property
    def engine_label(self):
        if self.engine == "openvdb":
            return "OpenVDB meshToVolume"
        used = self.runs[0][1]["engine"] if self.runs else "?"
        label = used if self.engine == used else f"{self.engine} → {used}"
        return label + (", short rays" if self.rays == "short" else "")

    @property
    def target_label(self):
        return "UDF band ≤ √3/2 voxel" if self.engine == "openvdb" else self.target


def read_meta(runs_dir):
    meta = {}
    with open(os.path.join(runs_dir, "meta.tsv")) as f:
        for line in f:
            key, _, value = line.rstrip("\n").partition("\t")
            meta[key] = value
    return meta


def read_configs(runs_dir):
    configs = OrderedDict()
    with open(os.path.join(runs_dir, "manifest.tsv")) as f:
        for line in f:
            fields = line.rstrip("\n").split("\t")
            if fields[0] not in configs:
                configs[fields[0]] = Config(fields)
            configs[fields[0]].add(fields)
    return configs


def s(x):
    return f"{x:.3f}"


def ratio(a, b):
    return f"{a / b:.1f}×" if b > 0 else "—"


def main_table(configs, meta):
    rows = [
        "| mesh | resolution | target | engine | voxels | engine s | whole s | in-process s "
        "| Mvox/s | peak RSS MiB | runs |",
        "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for c in configs.values():
        head = f"| {c.mesh} | {c.resolution} | {c.target_label} | "
        if not c.ok:
            why = f"skipped (over {meta.get('vdb_timeout', '?')} s)" if c.skipped else \
                f"failed (exit {c.failures[0]})"
            rows.append(head + f"{c.engine} | {why} | | | | | | |")
            continue
        engine_s = c.best("engine_seconds")
        mvox = c.voxels / engine_s / 1e6 if engine_s > 0 else float("nan")
        rows.append(
            head + f"{c.engine_label} | {c.voxels:,} | {s(engine_s)} | {s(c.wall)} | "
            f"{s(c.best('total_seconds'))} | {mvox:.1f} | {c.rss:.0f} | {len(c.runs)} |")
    return rows


def openvdb_table(configs, meta, resolutions):
    rows = [
        "| resolution | OpenVDB voxels | topovox voxels | OpenVDB meshToVolume s | topovox engine s "
        "| engine ratio | OpenVDB whole s | topovox whole s | **whole ratio** (OpenVDB / topovox) |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for res in resolutions:
        vdb, tv = configs.get(f"openvdb-{res}"), configs.get(f"crosshair-auto-{res}")
        if not vdb or not tv or not tv.ok:
            continue
        if not vdb.ok:
            why = f"skipped (over {meta.get('vdb_timeout', '?')} s)" if vdb.skipped else "failed"
            rows.append(f"| {res} | {why} | {tv.voxels:,} | | {s(tv.best('engine_seconds'))} | | "
                        f"| {s(tv.wall)} | |")
            continue
        ve, te = vdb.best("engine_seconds"), tv.best("engine_seconds")
        rows.append(
            f"| {res} | {vdb.voxels:,} | {tv.voxels:,} | {s(ve)} | {s(te)} | {ratio(ve, te)} | "
            f"{s(vdb.wall)} | {s(tv.wall)} | **{ratio(vdb.wall, tv.wall)}** |")
    return rows


def rays_table(configs):
    rows = [
        "| resolution | long engine s | short engine s | **short / long** (engine) | long whole s "
        "| short whole s | short / long (whole) | long rays | short rays | same voxel count |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for c in configs.values():
        if c.rays != "short" or not c.ok:
            continue
        long_ = configs.get(f"crosshair-embree-{c.resolution}")
        if not long_ or not long_.ok:
            continue
        le, se = long_.best("engine_seconds"), c.best("engine_seconds")
        same = "yes" if long_.voxels == c.voxels else f"NO ({long_.voxels:,} vs {c.voxels:,})"
        rows.append(
            f"| {c.resolution} | {s(le)} | {s(se)} | **{ratio(se, le)}** | {s(long_.wall)} | "
            f"{s(c.wall)} | {ratio(c.wall, long_.wall)} | {long_.runs[0][1]['rays']:,} | "
            f"{c.runs[0][1]['rays']:,} | {same} |")
    return rows


def split_table(configs):
    rows = [
        "| mesh | triangles | voxels | load s | engine s | whole s |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for key in ("crosshair-auto-1024", "split-crosshair-auto-1024"):
        c = configs.get(key)
        if c and c.ok:
            st = c.runs[0][1]
            rows.append(f"| {c.mesh} | {st['triangles']:,} | {c.voxels:,} | "
                        f"{s(c.best('load_seconds'))} | {s(c.best('engine_seconds'))} | "
                        f"{s(c.wall)} |")
    return rows


def sanity_notes(configs, resolutions):
    notes = []
    for res in resolutions:
        counts = {k: configs[k].voxels for k in
                  (f"crosshair-embree-{res}", f"crosshair-projection-{res}", f"crosshair-auto-{res}")
                  if k in configs and configs[k].ok}
        if len(set(counts.values())) > 1:
            notes.append(f"crosshair at {res}: engines disagree on the voxel count: {counts}")
        elif counts:
            notes.append(f"crosshair at {res}: every engine gives {next(iter(counts.values())):,} "
                         "voxels")
        vdb, tv = configs.get(f"openvdb-{res}"), configs.get(f"crosshair-auto-{res}")
        if vdb and vdb.ok:
            far = max(st.get("max_distance_voxels", 0) for _, st in vdb.runs)
            half = vdb.runs[0][1].get("half_width_voxels", 0)
            notes.append(f"OpenVDB at {res}: largest active distance {far:.4f} voxel "
                         f"(half-width {half:.4f})" + ("" if far <= half else "  **(over!)**"))
        if vdb and vdb.ok and tv and tv.ok and vdb.voxels < tv.voxels:
            notes.append(f"at {res} the OpenVDB band ({vdb.voxels:,}) is smaller than crosshair "
                         f"({tv.voxels:,}): it should be a superset of the surface's voxels")
    c = configs.get("crosshair-auto-1024")
    if c and c.ok:
        dev = c.voxels / EXPECTED_CROSSHAIR_1024 - 1
        notes.append(f"crosshair at 1024: {c.voxels:,} voxels, {dev * 100:+.1f} % from the "
                     f"expected ~2.12 M" + ("" if abs(dev) < 0.02 else "  **(check this)**"))
    c16 = configs.get("split-crosshair-auto-1024")
    if c and c.ok and c16 and c16.ok:
        notes.append(f"split bunny (same surface, 16× the triangles) at 1024: {c16.voxels:,} voxels "
                     f"({c16.voxels - c.voxels:+,} vs the original; midpoints are rounded to "
                     "float, so a few voxel-face ties may flip)")
    for c in configs.values():
        if c.ok and not c.voxel_counts_agree:
            notes.append(f"{c.id}: the repetitions disagree on the voxel count")
    return notes


def main():
    runs_dir, out_path = sys.argv[1], sys.argv[2]
    meta, configs = read_meta(runs_dir), read_configs(runs_dir)
    resolutions = sorted({c.resolution for c in configs.values() if c.engine == "openvdb"})
    loads = [l for c in configs.values() for l in c.loads]
    lines = [
        "# topovox benchmark: bunny00",
        "",
        f"- date: {meta.get('start_date', '?')} to {meta.get('end_date', '?')}",
        f"- machine: {meta.get('nproc', '?')} cores (`nproc`), {meta.get('cpu', '?')}",
        f"- load average (1, 5, 15 min): {meta.get('start_load', '?')} at the start, "
        f"{meta.get('end_load', '?')} at the end; 1-min load before each run "
        f"{min(loads):.2f} to {max(loads):.2f}" if loads else "- load average: ?",
        f"- source: git {meta.get('git_head', '?')} (working tree as found); Release build; "
        f"{meta.get('threads', '?')} threads everywhere",
        f"- each configuration best of {meta.get('reps', '?')} (minimum of each time, maximum "
        f"peak RSS; a run over {meta.get('repeat_cap', '?')} s is not repeated, see `runs`)",
        "- *engine s*: topovox `engine_seconds` (after load, before write: setup + voxelization); "
        "for OpenVDB the `meshToVolume` call alone",
        "- *whole s*: wall time around the process (`date +%s.%N`), start-up, load, engine, "
        "write and exit; *in-process s*: the program's own `total_seconds`",
        "- topovox writes a `.vdb` (BoolGrid) in every run; the OpenVDB baseline writes nothing, "
        "so the whole-process ratio favours OpenVDB slightly",
        "- OpenVDB: `meshToVolume<FloatGrid>`, `UNSIGNED_DISTANCE_FIELD`, half-widths √3/2 voxel, "
        "same voxel size as topovox (longest side / N), voxel centres on topovox's voxel centres; "
        "its active voxels are every voxel whose centre is within √3/2 voxel of the surface",
        "",
        "## All runs",
        "",
        *main_table(configs, meta),
        "",
        "## OpenVDB meshToVolume vs topovox (crosshair, engine auto, .vdb output)",
        "",
        *openvdb_table(configs, meta, resolutions),
        "",
        "## What the long rays buy: crosshair, engine embree, `--rays short` vs `--rays long`",
        "",
        *rays_table(configs),
        "",
        "## Triangle count: bunny00 vs its 1-to-16 split (same surface), crosshair, auto, 1024",
        "",
        *split_table(configs),
        "",
        "## Sanity checks",
        "",
        *[f"- {n}" for n in sanity_notes(configs, resolutions)],
        "",
    ]
    text = "\n".join(lines)
    print(text)
    with open(out_path, "w") as f:
        f.write(text)
    failed = [c.id for c in configs.values() if not c.ok and not c.skipped]
    if failed:
        print(f"table.py: failed configurations: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
