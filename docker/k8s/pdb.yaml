# Voluntary disruptions (node drains, upgrades) take at most one server at a time: the others keep
# serving while it drains.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: topovox-server
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: topovox-server
