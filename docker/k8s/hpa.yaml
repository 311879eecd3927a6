# More replicas when the engine threads are busy (cpu requests = TOPOVOX_SERVER_THREADS).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: topovox-server
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: topovox-server
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
