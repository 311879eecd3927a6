# topovox-server replicas. Resources follow the server's own limits (the env below):
#   cpu    = TOPOVOX_SERVER_THREADS engine threads
#   memory = MAX_JOBS x MEMORY_BUDGET_MIB (running jobs) + CACHE_MIB (scene cache) + 512 Mi slack
#          = 2 x 1536 + 512 + 512 = 4096 Mi
apiVersion: apps/v1
kind: Deployment
metadata:
  name: topovox-server
  labels:
    app.kubernetes.io/name: topovox-server
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: topovox-server
  template:
    metadata:
      labels:
        app.kubernetes.io/name: topovox-server
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      terminationGracePeriodSeconds: 60
      containers:
        - name: topovox-server
          image: topovox:0.1.0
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
            - name: TOPOVOX_SERVER_MEMORY_BUDGET_MIB
              value: "1536"
            - name: TOPOVOX_SERVER_CACHE_MIB
              value: "512"
          resources:
            requests:
              cpu: "2"
              memory: 4096Mi
            limits:
              cpu: "2"
              memory: 4096Mi
          readinessProbe:
            grpc:
              port: 50051
              service: topovox.v1.Voxelizer
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
              service: ""
            initialDelaySeconds: 5
            periodSeconds: 10
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
