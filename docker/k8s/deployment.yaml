# topovox-server replicas. Resources follow the server's own limits (the env below):
#   cpu    = TOPOVOX_SERVER_THREADS engine threads
#   memory = MAX_JOBS x MEMORY_BUDGET_MIB (running jobs) + CACHE_MIB (scene cache)
#            + (MAX_QUEUED + MAX_JOBS) x MAX_MESSAGE_MIB (inline scenes of queued and running jobs)
#            + 256 Mi for the process itself (libraries, gRPC buffers)
#          = 2 x 1536 + 512 + (4 + 2) x 64 + 256 = 4224 Mi
# TLS: the servers' certificate and key come from the Secret `topovox-server-tls` (the keys
# tls.crt, tls.key and ca.crt, as cert-manager writes them; or
#   kubectl create secret generic topovox-server-tls --from-file=tls.crt=server.pem \
#     --from-file=tls.key=server.key --from-file=ca.crt=ca.pem
# ). The certificate names `topovox-server` (clients check that name with --tls-server-name, see
# service.yaml) and whatever DNS names clients dial.
# The HorizontalPodAutoscaler (hpa.yaml) owns the replica count, so there is no `replicas:` here
# (it would reset the HPA's choice at every apply). Replace `registry.example.com` with the
# registry you push the image to (docker tag topovox:0.1.0 REGISTRY/topovox:0.1.0).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: topovox-server
  labels:
    app.kubernetes.io/name: topovox-server
spec:
  selector:
    matchLabels:
      app.kubernetes.io/name: topovox-server
  template:
    metadata:
      labels:
        app.kubernetes.io/name: topovox-server
    spec:
      # Pod Security "restricted": non-root, no privilege escalation, every capability dropped,
      # the runtime's default seccomp profile.
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
        # The Secret's files belong to this group (mode 0440 below), so the server can read its key.
        fsGroup: 10001
      volumes:
        - name: tls
          secret:
            secretName: topovox-server-tls
            defaultMode: 0440
            items:
              - key: tls.crt
                path: tls.crt
              - key: tls.key
                path: tls.key
              - key: ca.crt
                path: ca.crt
      # preStop (5 s, so that endpoints drop the pod first) + the server's drain (30 s) + margin.
      terminationGracePeriodSeconds: 60
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: topovox-server
        - maxSkew: 1
          topologyKey: topology.kubernetes.io/zone
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: topovox-server
      containers:
        - name: topovox-server
          image: registry.example.com/topovox:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
          env:
            - name: TOPOVOX_SERVER_LISTEN
              value: "0.0.0.0:50051"
            - name: TOPOVOX_SERVER_THREADS
              value: "2"
            - name: TOPOVOX_SERVER_MAX_JOBS
              value: "2"
            - name: TOPOVOX_SERVER_MAX_QUEUED
              value: "4"
            - name: TOPOVOX_SERVER_MAX_MESSAGE_MIB
              value: "64"
            - name: TOPOVOX_SERVER_MEMORY_BUDGET_MIB
              value: "1536"
            - name: TOPOVOX_SERVER_CACHE_MIB
              value: "512"
            # Connections end after 5 min (in-flight calls finish within the drain's grace), so
            # clients of the headless Service reconnect and see replicas the HPA added.
            - name: TOPOVOX_SERVER_MAX_CONNECTION_AGE_SECONDS
              value: "300"
            # TLS (plaintext on the pod's address is refused without TOPOVOX_SERVER_INSECURE=1).
            - name: TOPOVOX_SERVER_TLS_CERT
              value: /etc/topovox/tls/tls.crt
            - name: TOPOVOX_SERVER_TLS_KEY
              value: /etc/topovox/tls/tls.key
            - name: TOPOVOX_SERVER_INSECURE
              value: "0"
            # Bearer tokens (TOPOVOX_SERVER_TOKEN_FILE, in the works) would come from a Secret too.
          volumeMounts:
            - name: tls
              mountPath: /etc/topovox/tls
              readOnly: true
          resources:
            requests:
              cpu: "2"
              memory: 4224Mi
            limits:
              cpu: "2"
              memory: 4224Mi
          lifecycle:
            # Kubernetes removes the pod from the Service's endpoints while SIGTERM is already on
            # its way: a short wait first, so that no new call arrives once the drain has begun.
            preStop:
              exec:
                command: ["sleep", "5"]
          # The kubelet's own grpc probes speak plaintext only, so the probes are `topovox health`
          # in the container, checking the server's certificate against the Secret's CA.
          readinessProbe:
            exec:
              command: ["topovox", "health", "--timeout", "2", "--tls-ca", "/etc/topovox/tls/ca.crt",
                        "--tls-server-name", "topovox-server", "--service", "topovox.v1.Voxelizer"]
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:
            exec:
              command: ["topovox", "health", "--timeout", "2", "--tls-ca", "/etc/topovox/tls/ca.crt",
                        "--tls-server-name", "topovox-server"]
            initialDelaySeconds: 5
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities:
              drop: ["ALL"]
            seccompProfile:
              type: RuntimeDefault
