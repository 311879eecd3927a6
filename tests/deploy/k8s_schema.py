#!/usr/bin/env python3
"""Checks docker/k8s/*.yaml and docker/k8s/clients/*.yaml against the Kubernetes API's JSON schemas
(types, required fields, enums; not unknown fields) as the npm package kubernetes-models (MIT)
ships them, with tests/deploy/k8s_schema.mjs under node. The package is not committed: it is taken
from $TOPOVOX_K8S_MODELS (a node_modules directory) or CACHE_DIR/node_modules, installed there
with npm when missing. Without node, or when npm cannot fetch it (offline), the test is skipped
(exit 77).

usage: k8s_schema.py REPO_ROOT CACHE_DIR
"""
import glob
import json
import os
import shutil
import subprocess
import sys

import yaml

PACKAGE = "kubernetes-models@5.1.0"
SKIP = 77
root, cache = sys.argv[1], sys.argv[2]


def skip(why):
    print("k8s_schema: skipped:", why)
    sys.exit(SKIP)


if not shutil.which("node"):
    skip("no node")
modules = os.environ.get("TOPOVOX_K8S_MODELS") or os.path.join(cache, "node_modules")
if not os.path.isdir(os.path.join(modules, "kubernetes-models")):
    if not shutil.which("npm"):
        skip("no npm to install " + PACKAGE)
    os.makedirs(cache, exist_ok=True)
    try:
        r = subprocess.run(["npm", "install", "--prefix", cache, "--no-audit", "--no-fund",
                            "--no-save", "--silent", PACKAGE], capture_output=True, text=True,
                           timeout=150)
    except subprocess.TimeoutExpired:
        skip("npm install %s took over 150 s (offline?)" % PACKAGE)
    if r.returncode != 0:
        skip("npm install %s failed (offline?): %s" % (PACKAGE, r.stderr.strip()[-300:]))

objects = []
for f in sorted(glob.glob(os.path.join(root, "docker/k8s/*.yaml")) +
                glob.glob(os.path.join(root, "docker/k8s/clients/*.yaml"))):
    with open(f) as fh:
        objects += [{"file": os.path.relpath(f, root), "doc": d} for d in yaml.safe_load_all(fh) if d]
kinds = {o["doc"]["kind"] for o in objects}
if not {"Deployment", "Service", "HorizontalPodAutoscaler", "PodDisruptionBudget", "Job"} <= kinds:
    print("k8s_schema: FAIL: expected a Deployment, Service, HPA, PDB and Job, found", sorted(kinds))
    sys.exit(1)
r = subprocess.run(["node", os.path.join(root, "tests/deploy/k8s_schema.mjs"), modules],
                   input=json.dumps(objects), text=True)
sys.exit(r.returncode)
