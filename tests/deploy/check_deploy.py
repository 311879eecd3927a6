#!/usr/bin/env python3
"""Parses docker/Dockerfile, docker/compose.yaml and docker/k8s/*.yaml and checks that they agree:
image name and tag, the gRPC port, health checks and probes, the server limits (environment) and
the resources sized from them. With the built executables it also starts topovox-server with the
Deployment's environment (listen moved to an ephemeral loopback port) and asks `topovox health`.

usage: check_deploy.py REPO_ROOT [TOPOVOX_SERVER TOPOVOX_CLI]
"""
import os
import re
import shutil
import subprocess
import sys
import time

import yaml

root = sys.argv[1]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)


def read(rel):
    with open(os.path.join(root, rel)) as f:
        return f.read()


# --- the repository's own facts
version = read("VERSION").strip()
image = "topovox:" + version
proto = read("proto/topovox/v1/voxelizer.proto")
package = re.search(r"^package (\S+);", proto, re.M).group(1)
health_service = package + "." + re.search(r"^service (\w+)", proto, re.M).group(1)

# --- Dockerfile
docker = read("docker/Dockerfile")
lines = [l for l in re.sub(r"\\\n", " ", docker).splitlines() if l.strip() and not l.startswith("#")]
froms = [l.split()[1:] for l in lines if l.startswith("FROM ")]
check(len(froms) == 2, "Dockerfile: two stages")
check(froms[0][0] == "debian:bookworm", "Dockerfile: build stage on debian:bookworm")
check(froms[-1][0] == "debian:bookworm-slim", "Dockerfile: runtime on debian:bookworm-slim")
check("./scripts/install-deps.sh" in docker and "./scripts/build.sh" in docker,
      "Dockerfile: builds with scripts/install-deps.sh and scripts/build.sh")
user = [l.split()[1] for l in lines if l.startswith("USER ")]
check(user and not user[-1].startswith("0") and user[-1] != "root", "Dockerfile: non-root USER")
uid = user[-1].split(":")[0] if user else ""
exposed = [l.split()[1] for l in lines if l.startswith("EXPOSE ")]
check(len(exposed) == 1, "Dockerfile: one EXPOSE")
port = int(exposed[0]) if exposed else 0
env = {}
for l in lines:
    if l.startswith("ENV "):
        for k, v in re.findall(r"(\w+)=(\S+)", l):
            env[k] = v
check(env.get("TOPOVOX_SERVER_LISTEN") == "0.0.0.0:%d" % port, "Dockerfile: listens on EXPOSE port")
hc = [l for l in lines if l.startswith("HEALTHCHECK ")]
check(hc and '"topovox", "health", "--server", "127.0.0.1:%d"' % port in hc[0],
      "Dockerfile: HEALTHCHECK runs topovox health on the exposed port")
runtime_stage = docker.split("AS runtime")[-1]
for pkg in re.findall(r"\b(lib[a-z0-9.+-]+)", runtime_stage.split("rm -rf")[0]):
    check(not pkg.endswith("-dev"), "Dockerfile: runtime has no -dev package (" + pkg + ")")
    if shutil.which("dpkg-query"):
        ok = subprocess.run(["dpkg-query", "-W", pkg], capture_output=True).returncode == 0
        check(ok, "Dockerfile: runtime package %s is a Debian 12 package (installed here)" % pkg)
check(re.search(r"COPY --from=build /out/ /usr/local/bin/", docker), "Dockerfile: copies binaries")

# --- compose
compose = yaml.safe_load(read("docker/compose.yaml"))
services = compose["services"]
servers = {n: s for n, s in services.items() if s.get("healthcheck")}
check(len(servers) >= 2, "compose: several server replicas")
for name, s in servers.items():
    check(s["image"] == image, "compose %s: image %s" % (name, image))
    check(s["build"]["dockerfile"] == "docker/Dockerfile", "compose %s: builds docker/Dockerfile" % name)
    check(str(port) in [str(p) for p in s["expose"]], "compose %s: exposes %d" % (name, port))
    for k, v in env.items():
        check(str(s["environment"].get(k)) == v, "compose %s: %s=%s as the Dockerfile" % (name, k, v))
    test = s["healthcheck"]["test"]
    check(test[1:4] == ["topovox", "health", "--server"] and test[4] == "127.0.0.1:%d" % port,
          "compose %s: healthcheck is topovox health on %d" % (name, port))
load = services.get("load")
check(load is not None and load["image"] == image and load["entrypoint"] == ["topovox-load"],
      "compose: a topovox-load client on the same image")
if load:
    cmd = load["command"]
    targets = cmd[cmd.index("--server") + 1].split(",")
    check(sorted(targets) == sorted("%s:%d" % (n, port) for n in servers),
          "compose: the load client's --server lists every replica on %d" % port)
    for n in servers:
        check(load["depends_on"][n]["condition"] == "service_healthy",
              "compose: load waits for %s to be healthy" % n)

# --- Kubernetes
docs = []
for f in sorted(os.listdir(os.path.join(root, "docker/k8s"))):
    if f.endswith(".yaml"):
        docs += [d for d in yaml.safe_load_all(read("docker/k8s/" + f)) if d]
kinds = {d["kind"]: d for d in docs}
for k in ("Deployment", "Service", "HorizontalPodAutoscaler"):
    check(k in kinds, "k8s: a " + k)
dep, svc, hpa = kinds.get("Deployment"), kinds.get("Service"), kinds.get("HorizontalPodAutoscaler")
if dep:
    pod = dep["spec"]["template"]
    c = pod["spec"]["containers"][0]
    check(c["image"] == image, "k8s Deployment: image " + image)
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}
    check(ports.get("grpc") == port, "k8s Deployment: containerPort grpc = %d" % port)
    kenv = {e["name"]: e["value"] for e in c["env"]}
    check(kenv == env, "k8s Deployment: env equals the Dockerfile's ENV")
    for probe, service in (("readinessProbe", health_service), ("livenessProbe", "")):
        p = c.get(probe, {}).get("grpc", {})
        check(p.get("port") == port, "k8s %s: grpc probe on %d" % (probe, port))
        check(p.get("service") == service, "k8s %s: grpc.health.v1 service '%s'" % (probe, service))
    check(str(pod["spec"]["securityContext"].get("runAsUser")) == uid and
          pod["spec"]["securityContext"].get("runAsNonRoot") is True,
          "k8s Deployment: runs as the image's non-root user")
    res = c["resources"]
    threads = int(kenv.get("TOPOVOX_SERVER_THREADS", "0"))
    need_mib = (int(kenv["TOPOVOX_SERVER_MAX_JOBS"]) * int(kenv["TOPOVOX_SERVER_MEMORY_BUDGET_MIB"]) +
                int(kenv["TOPOVOX_SERVER_CACHE_MIB"]))
    for kind in ("requests", "limits"):
        check(str(res[kind]["cpu"]) == str(threads), "k8s resources.%s.cpu = engine threads" % kind)
        mem = res[kind]["memory"]
        check(mem.endswith("Mi") and int(mem[:-2]) >= need_mib,
              "k8s resources.%s.memory >= jobs x budget + cache = %d Mi" % (kind, need_mib))
    labels = pod["metadata"]["labels"]
    check(all(labels.get(k) == v for k, v in dep["spec"]["selector"]["matchLabels"].items()),
          "k8s Deployment: selector matches the pod labels")
if svc and dep:
    check(svc["spec"].get("clusterIP") == "None", "k8s Service: headless (clusterIP: None)")
    labels = dep["spec"]["template"]["metadata"]["labels"]
    check(all(labels.get(k) == v for k, v in svc["spec"]["selector"].items()),
          "k8s Service: selects the Deployment's pods")
    sp = svc["spec"]["ports"][0]
    check(sp["port"] == port and sp["targetPort"] in ("grpc", port), "k8s Service: port %d" % port)
if hpa and dep:
    t = hpa["spec"]["scaleTargetRef"]
    check(t["kind"] == "Deployment" and t["name"] == dep["metadata"]["name"],
          "k8s HPA: scales the Deployment")
    check(hpa["spec"]["minReplicas"] <= dep["spec"]["replicas"] <= hpa["spec"]["maxReplicas"],
          "k8s HPA: the Deployment's replicas within [min, max]")

# --- the environment is understood by the real server
if len(sys.argv) >= 4 and dep:
    server_bin, cli_bin = sys.argv[2], sys.argv[3]
    e = dict(os.environ)
    e.update(env)
    e["TOPOVOX_SERVER_LISTEN"] = "127.0.0.1:0"
    p = subprocess.Popen([server_bin], env=e, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        line = p.stdout.readline()
        m = re.search(r":(\d+)\s*$", line)
        check(m is not None, "server with the Deployment's env: listens (got %r, %s)" %
              (line, p.stderr.read() if p.poll() is not None else ""))
        if m:
            for service in ("", health_service):
                r = subprocess.run([cli_bin, "health", "--server", "127.0.0.1:" + m.group(1),
                                    "--service", service], capture_output=True, text=True)
                check(r.returncode == 0 and "SERVING" in r.stdout,
                      "topovox health --service '%s': %s%s" % (service, r.stdout, r.stderr))
    finally:
        p.kill()
        p.wait()

for f in failures:
    print("FAIL:", f)
print("check_deploy: %d checks failed" % len(failures) if failures else "check_deploy: all consistent")
sys.exit(1 if failures else 0)
