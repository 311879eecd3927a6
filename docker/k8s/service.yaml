# Headless: the DNS name resolves to every ready pod, so clients balance themselves with gRPC
# round_robin (topovox-load --server dns:///topovox-server.NAMESPACE.svc.cluster.local:50051).
# The servers speak TLS: clients give the CA (ca.crt of the Secret topovox-server-tls) and check
# the certificate's name `topovox-server`, e.g. --tls-ca ca.crt --tls-server-name topovox-server
# (clients/load-job.yaml runs topovox-load that way).
apiVersion: v1
kind: Service
metadata:
  name: topovox-server
  labels:
    app.kubernetes.io/name: topovox-server
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: topovox-server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
