#!/usr/bin/env python3
"""Parses docker/Dockerfile, docker/compose.yaml and docker/k8s/*.yaml and checks that they agree:
image name and tag, the gRPC port, health checks and probes, the server limits (environment) and
the resources sized from them. With the built executables it also starts topovox-server with the
Deployment's environment (listen moved to an ephemeral loopback port) and asks `topovox health`.

usage: check_deploy.py REPO_ROOT [TOPOVOX_SERVER TOPOVOX_CLI]
"""
import json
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
# Without --server, `topovox health` follows TOPOVOX_SERVER_LISTEN (checked live below); a
# hard-coded port would turn the container unhealthy when the listen address moves.
check(hc and '"topovox", "health"' in hc[0] and "--server" not in hc[0],
      "Dockerfile: HEALTHCHECK runs topovox health where the server listens (no fixed --server)")
check(int(env.get("TOPOVOX_SERVER_MAX_CONNECTION_AGE_SECONDS", "0")) > 0,
      "Dockerfile: a maximum connection age, so round_robin clients see new replicas")
runtime_stage = docker.split("AS runtime")[-1]
for pkg in re.findall(r"\b(lib[a-z0-9.+-]+)", runtime_stage.split("rm -rf")[0]):
    check(not pkg.endswith("-dev"), "Dockerfile: runtime has no -dev package (" + pkg + ")")
    if shutil.which("dpkg-query"):
        ok = subprocess.run(["dpkg-query", "-W", pkg], capture_output=True).returncode == 0
        check(ok, "Dockerfile: runtime package %s is a Debian 12 package (installed here)" % pkg)
check(re.search(r"COPY --from=build /out/bin/ /usr/local/bin/", docker), "Dockerfile: copies binaries")
check(re.search(r"COPY --from=build /out/lib/topovox/ /usr/local/lib/topovox/", docker),
      "Dockerfile: copies the writer modules where the executables look (../lib/topovox)")
check("libopenimageio" in runtime_stage,
      "Dockerfile: the runtime can install libopenimageio for the image module")
check("libblosc1" in runtime_stage, "Dockerfile: the runtime has blosc (the .vdb writer's codec)")
check("libopenvdb" not in runtime_stage, "Dockerfile: no OpenVDB in the runtime (nothing loads it)")
build_stage = docker.split("AS runtime")[0]
check("-DTOPOVOX_BUILD_TESTS=OFF" in build_stage, "Dockerfile: the image build compiles no tests")
check("apt-get clean" in runtime_stage and "/var/lib/apt/lists" in runtime_stage,
      "Dockerfile: the runtime stage cleans apt's caches itself")
gid = user[-1].split(":")[1] if user and ":" in user[-1] else ""
check(re.search(r"groupadd [^&]*--gid %s\b" % re.escape(gid), runtime_stage) and
      re.search(r"useradd [^&]*--uid %s [^&]*--gid %s\b" % (re.escape(uid), re.escape(gid)),
                runtime_stage),
      "Dockerfile: USER %s:%s has a group entry of that gid" % (uid, gid))
drain_s = int(env.get("TOPOVOX_SERVER_DRAIN_SECONDS", "30"))


def seconds(text):
    m = re.fullmatch(r"(\d+)(s|m)?", str(text))
    return int(m.group(1)) * (60 if m.group(2) == "m" else 1) if m else -1

# --- compose
compose = yaml.safe_load(read("docker/compose.yaml"))
services = compose["services"]
servers = {n: s for n, s in services.items() if s.get("healthcheck", {}).get("test")}
check(len(servers) >= 2, "compose: several server replicas")
for name, s in servers.items():
    check(s["image"] == image, "compose %s: image %s" % (name, image))
    check(s["build"]["dockerfile"] == "docker/Dockerfile", "compose %s: builds docker/Dockerfile" % name)
    check(str(port) in [str(p) for p in s["expose"]], "compose %s: exposes %d" % (name, port))
    for k, v in env.items():
        check(str(s["environment"].get(k)) == v, "compose %s: %s=%s as the Dockerfile" % (name, k, v))
    test = s["healthcheck"]["test"]
    check(test[1:3] == ["topovox", "health"] and "--server" not in test,
          "compose %s: healthcheck is topovox health where the server listens" % name)
    check(seconds(s.get("stop_grace_period", "10s")) >= drain_s + 5,
          "compose %s: stop_grace_period covers the %d s drain (Docker's default is 10 s)" %
          (name, drain_s))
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
    check(load.get("healthcheck", {}).get("disable") is True,
          "compose: the load client does not inherit the server's HEALTHCHECK")

# --- Kubernetes
docs = []
for f in sorted(os.listdir(os.path.join(root, "docker/k8s"))):
    if f.endswith(".yaml"):
        docs += [d for d in yaml.safe_load_all(read("docker/k8s/" + f)) if d]
kinds = {d["kind"]: d for d in docs}
for k in ("Deployment", "Service", "HorizontalPodAutoscaler", "PodDisruptionBudget"):
    check(k in kinds, "k8s: a " + k)
dep, svc, hpa = kinds.get("Deployment"), kinds.get("Service"), kinds.get("HorizontalPodAutoscaler")
if dep:
    pod = dep["spec"]["template"]
    c = pod["spec"]["containers"][0]
    registry = c["image"].split("/")[0] if "/" in c["image"] else ""
    check(c["image"].endswith("/" + image) and ("." in registry or ":" in registry),
          "k8s Deployment: image REGISTRY/%s (a registry host, not a bare local name)" % image)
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
    # Running jobs' budgets, the cache, and the inline scenes queued and running jobs can hold.
    jobs, queued = int(kenv["TOPOVOX_SERVER_MAX_JOBS"]), int(kenv.get("TOPOVOX_SERVER_MAX_QUEUED", "16"))
    need_mib = (jobs * int(kenv["TOPOVOX_SERVER_MEMORY_BUDGET_MIB"]) +
                int(kenv["TOPOVOX_SERVER_CACHE_MIB"]) +
                (jobs + queued) * int(kenv.get("TOPOVOX_SERVER_MAX_MESSAGE_MIB", "64")))
    for kind in ("requests", "limits"):
        check(str(res[kind]["cpu"]) == str(threads), "k8s resources.%s.cpu = engine threads" % kind)
        mem = res[kind]["memory"]
        check(mem.endswith("Mi") and int(mem[:-2]) >= need_mib,
              "k8s resources.%s.memory >= jobs x budget + cache + inline scenes = %d Mi" %
              (kind, need_mib))
    labels = pod["metadata"]["labels"]
    check(all(labels.get(k) == v for k, v in dep["spec"]["selector"]["matchLabels"].items()),
          "k8s Deployment: selector matches the pod labels")
    # Pod Security Standards, "restricted" profile.
    psc, csc = pod["spec"].get("securityContext", {}), c.get("securityContext", {})
    check(csc.get("allowPrivilegeEscalation") is False, "k8s restricted: allowPrivilegeEscalation false")
    check(csc.get("capabilities", {}).get("drop") == ["ALL"], "k8s restricted: capabilities.drop [ALL]")
    check(csc.get("runAsNonRoot", psc.get("runAsNonRoot")) is True, "k8s restricted: runAsNonRoot")
    check(csc.get("seccompProfile", psc.get("seccompProfile", {})).get("type") in
          ("RuntimeDefault", "Localhost"), "k8s restricted: seccompProfile RuntimeDefault")
    check(not csc.get("privileged") and not pod["spec"].get("hostNetwork"),
          "k8s restricted: not privileged, no host network")
    check(pod["spec"].get("topologySpreadConstraints"), "k8s Deployment: replicas spread over nodes")
    pre = c.get("lifecycle", {}).get("preStop", {}).get("exec", {}).get("command", [])
    pre_s = int(pre[1]) if len(pre) == 2 and pre[0] == "sleep" else -1
    check(pre_s > 0, "k8s Deployment: a preStop wait before the drain")
    check(pod["spec"].get("terminationGracePeriodSeconds", 30) >= pre_s + drain_s + 5,
          "k8s Deployment: terminationGracePeriodSeconds covers preStop + the %d s drain" % drain_s)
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
    check("replicas" not in dep["spec"],
          "k8s Deployment: no replicas (the HPA owns the count; apply would reset it)")
    check(1 <= hpa["spec"]["minReplicas"] <= hpa["spec"]["maxReplicas"], "k8s HPA: min <= max")
pdb = kinds.get("PodDisruptionBudget")
if pdb and dep:
    labels = dep["spec"]["template"]["metadata"]["labels"]
    check(all(labels.get(k) == v for k, v in pdb["spec"]["selector"]["matchLabels"].items()),
          "k8s PodDisruptionBudget: selects the Deployment's pods")
    check(pdb["spec"].get("maxUnavailable") == 1 or
          (hpa and 0 < pdb["spec"].get("minAvailable", 0) < hpa["spec"]["minReplicas"]),
          "k8s PodDisruptionBudget: one pod at a time")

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
            # The image's HEALTHCHECK command as written, in a container whose listen address
            # names another port (the wildcard host, as in the image): it must find the server.
            cmd = json.loads(re.search(r"CMD (\[.*\])", hc[0]).group(1)) if hc else []
            if cmd and cmd[0] == "topovox":
                he = dict(e)
                he.pop("TOPOVOX_SERVER_PORT", None)
                he["TOPOVOX_SERVER_LISTEN"] = "0.0.0.0:" + m.group(1)
                r = subprocess.run([cli_bin] + cmd[1:], env=he, capture_output=True, text=True)
                check(r.returncode == 0 and "SERVING" in r.stdout,
                      "the Dockerfile's HEALTHCHECK with TOPOVOX_SERVER_LISTEN=0.0.0.0:%s: %s%s" %
                      (m.group(1), r.stdout, r.stderr))
    finally:
        p.kill()
        p.wait()

for f in failures:
    print("FAIL:", f)
print("check_deploy: %d checks failed" % len(failures) if failures else "check_deploy: all consistent")
sys.exit(1 if failures else 0)
