# TLS between the clients and the three servers, over docker/compose.yaml:
#   TOPOVOX_TLS_DIR=/path/to/certs docker-compose -f docker/compose.yaml -f docker/compose.tls.yaml up
# TOPOVOX_TLS_DIR holds ca.pem (the CA), server.pem and server.key (the servers' certificate and
# its unencrypted key, readable by uid 10001); docker/check.sh makes throwaway ones with openssl.
# The certificate must name every address clients check: server1..3 (one replica each),
# topovox-server (round_robin and sharded clients, with --tls-server-name topovox-server, since
# their channel's authority is a list), and 127.0.0.1 (the healthcheck, and the host port).
x-tls-server: &tls-server
  environment:
    TOPOVOX_SERVER_TLS_CERT: /etc/topovox/tls/server.pem
    TOPOVOX_SERVER_TLS_KEY: /etc/topovox/tls/server.key
    # TLS: plaintext on the container's network address is no longer allowed.
    TOPOVOX_SERVER_INSECURE: "0"
  volumes:
    - ${TOPOVOX_TLS_DIR:?set TOPOVOX_TLS_DIR to the directory of ca.pem, server.pem, server.key}:/etc/topovox/tls:ro
  # The image's HEALTHCHECK speaks plaintext; this one verifies the server against the CA (on
  # 127.0.0.1 and the port of TOPOVOX_SERVER_LISTEN, as without TLS).
  healthcheck:
    test: ["CMD", "topovox", "health", "--timeout", "2", "--tls-ca", "/etc/topovox/tls/ca.pem"]

services:
  server1:
    <<: *tls-server
  server2:
    <<: *tls-server
  server3:
    <<: *tls-server
  load:
    # Only the CA: the client has no business with the servers' key.
    volumes:
      - ${TOPOVOX_TLS_DIR:?set TOPOVOX_TLS_DIR}/ca.pem:/etc/topovox/tls/ca.pem:ro
    command:
      - "--server"
      - "server1:50051,server2:50051,server3:50051"
      - "--tls-ca"
      - "/etc/topovox/tls/ca.pem"
      - "--tls-server-name"
      - "topovox-server"
      - "--concurrency"
      - "16"
      - "--duration"
      - "30"
      - "--warmup"
      - "2"
      - "--resolution"
      - "64"
