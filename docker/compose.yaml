# Three topovox-server replicas and a topovox-load client spreading calls over them with gRPC
# round_robin. `docker compose -f docker/compose.yaml up --build` (from the repository root);
# the load client prints its report and exits.
x-server: &server
  image: topovox:0.1.0
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    TOPOVOX_SERVER_LISTEN: "0.0.0.0:50051"
    TOPOVOX_SERVER_THREADS: "2"
    TOPOVOX_SERVER_MAX_JOBS: "2"
    TOPOVOX_SERVER_MAX_QUEUED: "4"
    TOPOVOX_SERVER_MAX_MESSAGE_MIB: "64"
    TOPOVOX_SERVER_MEMORY_BUDGET_MIB: "1536"
    TOPOVOX_SERVER_CACHE_MIB: "512"
    TOPOVOX_SERVER_MAX_CONNECTION_AGE_SECONDS: "300"
    TOPOVOX_SERVER_INSECURE: "1"
  expose:
    - "50051"
  healthcheck:
    test: ["CMD", "topovox", "health", "--timeout", "2"]
    interval: 10s
    timeout: 3s
    retries: 3
    start_period: 5s
  # SIGTERM starts the server's drain (--drain-seconds, 30 s by default); Docker's own 10 s default
  # would SIGKILL it mid-job (exit 137, clients see "Socket closed").
  stop_grace_period: 45s
  restart: unless-stopped

services:
  server1:
    <<: *server
    # The host port (TOPOVOX_HOST_PORT, e.g. 127.0.0.1:50151 to keep it off the network).
    ports:
      - "${TOPOVOX_HOST_PORT:-50051}:50051"
  server2:
    <<: *server
  server3:
    <<: *server
  load:
    image: topovox:0.1.0
    entrypoint: ["topovox-load"]
    # The image's HEALTHCHECK asks a server on this container, and the load client is none.
    healthcheck:
      disable: true
    command:
      - "--server"
      - "server1:50051,server2:50051,server3:50051"
      - "--concurrency"
      - "16"
      - "--duration"
      - "30"
      - "--warmup"
      - "2"
      - "--resolution"
      - "64"
    depends_on:
      server1:
        condition: service_healthy
      server2:
        condition: service_healthy
      server3:
        condition: service_healthy
    restart: "no"
