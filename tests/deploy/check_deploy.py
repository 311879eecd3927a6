#!/usr/bin/env python3
"""Parses docker/Dockerfile, docker/compose.yaml and docker/k8s/*.yaml and checks that they agree:
image name and tag, the gRPC port, health checks and probes, the server limits (environment) and
the resources sized from them; and the TLS wiring of compose.tls.yaml and the Kubernetes files (flags
and TOPOVOX_SERVER_* variables the executables know, certificate paths in read-only mounts that hold
them, certificate names). With the built executables it also starts topovox-server with the
Deployment's environment (listen moved to an ephemeral loopback port) and asks `topovox health`,
and, with openssl, the TLS settings of compose.tls.yaml and the Deployment with test certificates,
running their health commands as written.

usage: check_deploy.py REPO_ROOT [TOPOVOX_SERVER TOPOVOX_CLI]
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import yaml

root = sys.argv[1]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
    return bool(cond)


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
check("libopenvdb" not in runtime_stage,
      "Dockerfile: the runtime installs no OpenVDB itself (only as OpenImageIO's dependency)")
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

def check_restricted(where, spec):
    """Pod Security Standards, "restricted" profile, for every container of a pod spec."""
    psc = spec.get("securityContext", {})
    check(not spec.get("hostNetwork") and not spec.get("hostPID"), where + " restricted: no host namespaces")
    for c in spec.get("containers", []):
        csc, at = c.get("securityContext", {}), "%s (%s) restricted: " % (where, c.get("name"))
        check(csc.get("allowPrivilegeEscalation") is False, at + "allowPrivilegeEscalation false")
        check(csc.get("capabilities", {}).get("drop") == ["ALL"], at + "capabilities.drop [ALL]")
        check(csc.get("runAsNonRoot", psc.get("runAsNonRoot")) is True, at + "runAsNonRoot")
        check(csc.get("seccompProfile", psc.get("seccompProfile", {})).get("type") in
              ("RuntimeDefault", "Localhost"), at + "seccompProfile RuntimeDefault")
        check(not csc.get("privileged"), at + "not privileged")
    for v in spec.get("volumes", []):
        check(set(v) - {"name"} <= {"secret", "configMap", "emptyDir", "projected",
                                    "persistentVolumeClaim", "downwardAPI", "ephemeral", "csi"},
              "%s restricted: volume %s of an allowed type" % (where, v.get("name")))


def k8s_docs(folder):
    out = []
    for f in sorted(os.listdir(os.path.join(root, folder))):
        if f.endswith(".yaml"):
            out += [d for d in yaml.safe_load_all(read(folder + "/" + f)) if d]
    return out


# --- Kubernetes
docs = k8s_docs("docker/k8s")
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
    # The Dockerfile's ENV, with TLS on: the certificate and key added, plaintext switched off.
    check({k: v for k, v in kenv.items() if not k.startswith("TOPOVOX_SERVER_TLS_")} ==
          dict(env, TOPOVOX_SERVER_INSECURE="0"),
          "k8s Deployment: env equals the Dockerfile's ENV (but TOPOVOX_SERVER_INSECURE=0)")
    for probe, service in (("readinessProbe", health_service), ("livenessProbe", "")):
        # TLS: the kubelet's grpc probes speak plaintext only, so `topovox health` in the container.
        cmd = c.get(probe, {}).get("exec", {}).get("command", [])
        check(cmd[:2] == ["topovox", "health"] and "--server" not in cmd,
              "k8s %s: topovox health where the server listens (no fixed --server)" % probe)
        asked = cmd[cmd.index("--service") + 1] if "--service" in cmd else ""
        check(asked == service, "k8s %s: grpc.health.v1 service '%s'" % (probe, service))
        check("--tls-ca" in cmd, "k8s %s: checks the server's certificate (--tls-ca)" % probe)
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
    check_restricted("k8s Deployment", pod["spec"])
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

# --- TLS wiring (compose.tls.yaml, the Kubernetes files): every flag and TOPOVOX_SERVER_* variable
# is one the executables know, every certificate path lies in a read-only mount that holds that
# file, and the names clients check are in the certificate.
def usage_flags(rel, start):
    """The --flags of the usage text (a raw string literal starting with `start`) in file rel."""
    src = read(rel)
    text = src[src.index(start):]
    return set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", text[:text.index(')"')]))


server_flags = usage_flags("server/src/main.cpp", 'R"(topovox-server:')
client_flags = {"topovox": usage_flags("client/main.cpp", 'R"(topovox:'),
                "topovox-load": usage_flags("client/load/options.cpp", 'R"(topovox-load:')}
copied = re.search(r"cp ((?:build/\S+\s+)+)/out/bin/", docker)
image_bins = {os.path.basename(b) for b in copied.group(1).split()} if copied else set()
check(set(client_flags) <= image_bins, "Dockerfile: the image has topovox and topovox-load")
CERT_FLAGS = ("--tls-ca", "--tls-cert", "--tls-key", "--tls-client-ca")
check_sh = read("docker/check.sh")
# The files docker/check.sh leaves in TOPOVOX_TLS_DIR, and the names its server certificate holds.
made = set(re.findall(r"-(?:key)?out (\S+)", check_sh))
removed = re.search(r"rm -f ([^\n]*\.key[^\n]*)", check_sh)
made -= set(removed.group(1).split()) if removed else set()
san = re.search(r"subjectAltName=(\S+?)\"", check_sh)
san_names = {n.split(":", 1)[1] for n in san.group(1).split(",")} if san else set()
check("export TOPOVOX_TLS_DIR=" in check_sh, "check.sh: sets TOPOVOX_TLS_DIR for compose.tls.yaml")


def server_env_ok(where, environment):
    for name in environment:
        if name.startswith("TOPOVOX_SERVER_"):
            flag = "--" + name[len("TOPOVOX_SERVER_"):].lower().replace("_", "-")
            check(flag in server_flags, "%s: %s is a topovox-server flag (%s)" % (where, name, flag))


def in_mounts(where, path, mounts):
    """mounts: {target: names or None (a file mount)}; the path must be a file they provide."""
    for target, names in mounts.items():
        if names is None and path == target:
            return True
        if names is not None and path.startswith(target + "/") and path[len(target) + 1:] in names:
            return True
    failures.append("%s: %s is in none of its read-only mounts %s" % (where, path, sorted(mounts)))
    return False


def command_ok(where, cmd, mounts):
    """An image executable, with flags it knows, whose certificate files are mounted."""
    exe = cmd[0] if cmd else ""
    check(exe in client_flags, "%s: runs topovox or topovox-load (got %r)" % (where, exe))
    for i, a in enumerate(cmd[1:], 1):
        if a.startswith("--"):
            check(a in client_flags.get(exe, ()), "%s: %s is a flag of %s" % (where, a, exe))
        if a in CERT_FLAGS and i + 1 < len(cmd):
            in_mounts(where, cmd[i + 1], mounts)
    check("--tls-ca" in cmd, "%s: verifies the servers (--tls-ca)" % where)


def checked_name(cmd, default_host):
    """The name a client checks in the server's certificate."""
    if "--tls-server-name" in cmd:
        return cmd[cmd.index("--tls-server-name") + 1]
    return default_host


def compose_mounts(where, volumes):
    mounts = {}
    for v in volumes:
        m = re.fullmatch(r"(\$\{[^}]*\}[^:]*|[^:]+):([^:]+)(?::(ro|rw))?", v)
        if not check(m is not None and m.group(3) == "ro", "%s: volume %s is read-only" % (where, v)):
            continue
        source, target = m.group(1), m.group(2)
        if source.startswith("${TOPOVOX_TLS_DIR"):
            rest = source[source.index("}") + 1:]
            if rest:
                check(rest.lstrip("/") in made, "%s: %s is a file check.sh makes" % (where, rest))
            mounts[target] = None if rest else made
    return mounts


tls_setups = []  # (where, server env, health commands, mount targets), tried live below
tls_compose = yaml.safe_load(read("docker/compose.tls.yaml"))["services"]
for name in servers:
    where = "compose.tls.yaml " + name
    t = tls_compose.get(name, {})
    tenv = dict(services[name]["environment"], **t.get("environment", {}))
    server_env_ok(where, tenv)
    mounts = compose_mounts(where, t.get("volumes", []))
    check(tenv.get("TOPOVOX_SERVER_INSECURE") == "0", where + ": plaintext off (INSECURE=0)")
    for var in ("TOPOVOX_SERVER_TLS_CERT", "TOPOVOX_SERVER_TLS_KEY"):
        check(var in tenv and in_mounts(where + " " + var, tenv[var], mounts), where + ": sets " + var)
    test = t.get("healthcheck", {}).get("test", [])
    command_ok(where + " healthcheck", test[1:], mounts)
    check("--server" not in test, where + " healthcheck: where the server listens (no --server)")
    check(checked_name(test, "127.0.0.1") in san_names,
          where + " healthcheck: checks a name of check.sh's certificate")
    if not any(t[1:] == (tenv, [test[1:]], list(mounts)) for t in tls_setups):  # one per setup
        tls_setups.append((where, tenv, [test[1:]], list(mounts)))
if load and "load" in tls_compose:
    t = tls_compose["load"]
    where = "compose.tls.yaml load"
    cmd = ["topovox-load"] + t.get("command", [])
    mounts = compose_mounts(where, t.get("volumes", []))
    check(all(v is None for v in mounts.values()), where + ": only single files mounted (no key)")
    command_ok(where, cmd, mounts)
    check(cmd[cmd.index("--server") + 1] == load["command"][load["command"].index("--server") + 1],
          where + ": the same servers as compose.yaml's load client")
    check(checked_name(cmd, None) in san_names, where + ": checks a name of check.sh's certificate")
for name, s in services.items():
    server_env_ok("compose.yaml " + name, s.get("environment", {}))
server_env_ok("Dockerfile ENV", env)


def pod_mounts(where, spec, c):
    """The container's read-only secret mounts: {mountPath: the file names it shows}."""
    volumes = {v["name"]: v for v in spec.get("volumes", [])}
    mounts = {}
    for m in c.get("volumeMounts", []):
        v = volumes.get(m["name"], {})
        check(m.get("readOnly") is True, "%s: mount %s is read-only" % (where, m["name"]))
        if "secret" not in v:
            continue
        sec = v["secret"]
        items = sec.get("items")
        check(items, "%s: volume %s lists its Secret's keys (items)" % (where, m["name"]))
        mounts[m["mountPath"]] = {i["path"] for i in items or []}
        mode, psc = sec.get("defaultMode", 0o644), spec.get("securityContext", {})
        check(mode & 0o004 or (mode & 0o040 and psc.get("fsGroup") is not None and
                               psc.get("fsGroup") == psc.get("runAsGroup")),
              "%s: the Secret's files are readable by the container's user (mode %o)" % (where, mode))
    return mounts


tls_secret = None
server_name = None
if dep:
    pod = dep["spec"]["template"]
    c = pod["spec"]["containers"][0]
    kenv = {e["name"]: e["value"] for e in c["env"]}
    server_env_ok("k8s Deployment", kenv)
    mounts = pod_mounts("k8s Deployment", pod["spec"], c)
    for var in ("TOPOVOX_SERVER_TLS_CERT", "TOPOVOX_SERVER_TLS_KEY"):
        check(var in kenv and in_mounts("k8s Deployment " + var, kenv[var], mounts),
              "k8s Deployment: sets " + var)
    check(kenv.get("TOPOVOX_SERVER_INSECURE") == "0", "k8s Deployment: plaintext off (INSECURE=0)")
    names = [checked_name(c.get(p, {}).get("exec", {}).get("command", []), "127.0.0.1")
             for p in ("readinessProbe", "livenessProbe")]
    for p in ("readinessProbe", "livenessProbe"):
        command_ok("k8s " + p, c.get(p, {}).get("exec", {}).get("command", []), mounts)
    server_name = names[0]
    tls_setups.append(("k8s Deployment", kenv, [c.get(p, {}).get("exec", {}).get("command", [])
                                                for p in ("readinessProbe", "livenessProbe")],
                       list(mounts)))
    check(len(set(names)) == 1, "k8s probes: check one certificate name")
    secrets = [v["secret"]["secretName"] for v in pod["spec"].get("volumes", []) if "secret" in v]
    tls_secret = secrets[0] if secrets else None
clients = [d for d in k8s_docs("docker/k8s/clients") if d["kind"] == "Job"]
check(clients, "k8s clients/: a client Job")
for job in clients:
    where = "k8s Job " + job["metadata"]["name"]
    spec = job["spec"]["template"]["spec"]
    check_restricted(where, spec)
    for c in spec["containers"]:
        check(dep is not None and c["image"] == dep["spec"]["template"]["spec"]["containers"][0]["image"],
              where + ": the Deployment's image")
        mounts = pod_mounts(where, spec, c)
        command_ok(where, c.get("command", []) + c.get("args", []), mounts)
        cmd = c.get("command", []) + c.get("args", [])
        check(checked_name(cmd, None) == server_name,
              where + ": checks the name the probes check (%s)" % server_name)
        check(all("key" not in f for names in mounts.values() for f in names),
              where + ": the server's key is not mounted")
    for v in spec.get("volumes", []):
        if "secret" in v:
            check(v["secret"]["secretName"] == tls_secret, where + ": the CA of the servers' Secret")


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


def tls_live(server_bin, cli_bin, where, senv, commands, targets, certs):
    """The server with these TLS settings (mount targets moved to `certs`) and its health commands
    as written: SERVING over TLS, while plaintext health is refused."""
    def moved(text):
        for t in targets:
            text = text.replace(t + "/", certs + "/")
        return text
    e = dict(os.environ)
    e.update({k: moved(v) for k, v in senv.items()})
    e["TOPOVOX_SERVER_LISTEN"] = "127.0.0.1:0"
    p = subprocess.Popen([server_bin, "--quiet"], env=e, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        m = re.search(r"TLS, listening on .*:(\d+)\s*$", line)
        if not m:  # the server's own words on why (it exits at once on bad settings)
            p.wait(timeout=20)
            check(False, "%s: the server starts with TLS (got %r, %s)" % (where, line, p.stderr.read()))
            return
        he = dict(e, TOPOVOX_SERVER_LISTEN="0.0.0.0:" + m.group(1))
        for cmd in commands:
            r = subprocess.run([cli_bin] + [moved(a) for a in cmd[1:]], env=he,
                               capture_output=True, text=True)
            check(r.returncode == 0 and "SERVING" in r.stdout,
                  "%s: %s: %s%s" % (where, " ".join(cmd), r.stdout, r.stderr))
        r = subprocess.run([cli_bin, "health", "--timeout", "5"], env=he, capture_output=True)
        check(r.returncode != 0, where + ": plaintext health is refused by the TLS server")
    finally:
        p.kill()
        p.wait()


def test_certificates(d):
    """A CA and a server certificate for topovox-server and 127.0.0.1, under the file names of
    compose.tls.yaml (check.sh's) and of the Kubernetes Secret."""
    key = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    run = lambda *a: subprocess.run(["openssl"] + list(a), cwd=d, check=True, capture_output=True)
    run("req", "-x509", *key, "-keyout", "ca.key", "-out", "ca.pem", "-days", "1", "-subj", "/CN=ca")
    run("req", *key, "-keyout", "server.key", "-out", "server.csr", "-subj", "/CN=topovox-server")
    with open(os.path.join(d, "san.ext"), "w") as f:
        f.write("subjectAltName=DNS:topovox-server,IP:127.0.0.1\n")
    run("x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
        "-CAcreateserial", "-days", "1", "-out", "server.pem", "-extfile", "san.ext")
    for a, b in (("ca.pem", "ca.crt"), ("server.pem", "tls.crt"), ("server.key", "tls.key")):
        shutil.copy(os.path.join(d, a), os.path.join(d, b))


if len(sys.argv) >= 4 and shutil.which("openssl"):
    with tempfile.TemporaryDirectory() as certs:
        test_certificates(certs)
        for setup in tls_setups:
            tls_live(sys.argv[2], sys.argv[3], *setup, certs)
elif len(sys.argv) >= 4:
    print("check_deploy: no openssl, the TLS settings were not tried on the real server")

for f in failures:
    print("FAIL:", f)
print("check_deploy: %d checks failed" % len(failures) if failures else "check_deploy: all consistent")
sys.exit(1 if failures else 0)
