# topovox-server (gRPC) lands with the service issue; nothing is built here yet.
