# A client in the cluster: topovox-load against the headless Service over TLS, trusting only the
# CA of the Secret topovox-server-tls (its ca.crt; the key is not mounted). Not applied with the
# rest (kubectl apply -f docker/k8s/ does not descend here): kubectl apply -f docker/k8s/clients/
apiVersion: batch/v1
kind: Job
metadata:
  name: topovox-load
  labels:
    app.kubernetes.io/name: topovox-load
spec:
  backoffLimit: 0
  ttlSecondsAfterFinished: 3600
  template:
    metadata:
      labels:
        app.kubernetes.io/name: topovox-load
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      volumes:
        - name: ca
          secret:
            secretName: topovox-server-tls
            defaultMode: 0440
            items:
              - key: ca.crt
                path: ca.crt
      containers:
        - name: topovox-load
          image: registry.example.com/topovox:0.1.0
          imagePullPolicy: IfNotPresent
          command: ["topovox-load"]
          # NAMESPACE: the namespace of the Service (default here).
          args: ["--server", "dns:///topovox-server.default.svc.cluster.local:50051",
                 "--tls-ca", "/etc/topovox/tls/ca.crt", "--tls-server-name", "topovox-server",
                 "--concurrency", "16", "--duration", "30", "--warmup", "2", "--resolution", "64"]
          volumeMounts:
            - name: ca
              mountPath: /etc/topovox/tls
              readOnly: true
          resources:
            requests:
              cpu: "1"
              memory: 256Mi
            limits:
              cpu: "1"
              memory: 256Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities:
              drop: ["ALL"]
            seccompProfile:
              type: RuntimeDefault
