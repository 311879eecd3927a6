# topovox-server, topovox (the CLI: `topovox health` is the HEALTHCHECK) and topovox-load.
# Build: docker build -f docker/Dockerfile -t topovox:0.1.0 .   (from the repository root)
#
# Stage 1 builds with the very scripts the README and CI use (scripts/install-deps.sh,
# scripts/build.sh), so the image exercises the same steps.
FROM debian:bookworm AS build
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY scripts/install-deps.sh scripts/
RUN ./scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN TOPOVOX_JOBS=4 ./scripts/build.sh build -DTOPOVOX_BUILD_BENCH=OFF \
    && mkdir -p /out && cp build/server/topovox-server build/client/topovox \
       build/client/topovox-load /out/

# Stage 2: only the runtime libraries the three executables link (ldd of the build).
FROM debian:bookworm-slim AS runtime
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
      libabsl20220623 libassimp5 libc-ares2 libdraco7 libembree3-3 libgrpc++1.51 libgrpc29 \
      libminizip1 libprotobuf32 libre2-9 libssl3 libtbb12 libtinyxml2-9 \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin topovox
COPY --from=build /out/ /usr/local/bin/
USER 10001:10001
# The server's own limits, as environment (topovox-server reads TOPOVOX_SERVER_<FLAG>); the
# Kubernetes resources in docker/k8s/ are sized from these values.
ENV TOPOVOX_SERVER_LISTEN=0.0.0.0:50051 \
    TOPOVOX_SERVER_THREADS=2 \
    TOPOVOX_SERVER_MAX_JOBS=2 \
    TOPOVOX_SERVER_MEMORY_BUDGET_MIB=1536 \
    TOPOVOX_SERVER_CACHE_MIB=512 \
    TOPOVOX_SERVER_INSECURE=1
EXPOSE 50051
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["topovox", "health", "--server", "127.0.0.1:50051", "--timeout", "2"]
ENTRYPOINT ["topovox-server"]
