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
# No tests or benchmarks in the image build: CI builds and runs them; here they would double the
# build time for nothing.
RUN TOPOVOX_JOBS=4 ./scripts/build.sh build -DTOPOVOX_BUILD_TESTS=OFF -DTOPOVOX_BUILD_BENCH=OFF \
    && mkdir -p /out/bin /out/lib/topovox \
    && cp build/server/topovox-server build/client/topovox build/client/topovox-load /out/bin/ \
    && cp build/core/io/libtopovox_png.so build/core/io/libtopovox_image.so /out/lib/topovox/

# Stage 2: only the runtime libraries the three executables link (ldd of the build; .vdb needs no
# OpenVDB, only blosc), and those of the writer modules (the .png preview: zlib; 2D images and the
# server's inline textures: OpenImageIO), which the executables load from /usr/local/lib/topovox
# on first use. OpenImageIO brings some 250 libraries with it: --build-arg TOPOVOX_IMAGE_WRITERS=0
# leaves the modules and their libraries out (then .png outputs and inline textures are refused,
# saying so; .vdb is still written). Debian's libopenimageio2.4 depends on libopenvdb10.0 (its own
# .vdb reader), so with the modules OpenVDB's library is still installed, for OpenImageIO only.
FROM debian:bookworm-slim AS runtime
ARG TOPOVOX_IMAGE_WRITERS=1
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
      libabsl20220623 libassimp5 libblosc1 libc-ares2 libdraco7 libembree3-3 libgrpc++1.51 libgrpc29 \
      libminizip1 libprotobuf32 libre2-9 libssl3 libtbb12 libtinyxml2-9 \
    && if [ "$TOPOVOX_IMAGE_WRITERS" = 1 ]; then \
         apt-get install -y -qq --no-install-recommends libopenimageio2.4; fi \
    && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb \
    && groupadd --system --gid 10001 topovox \
    && useradd --system --uid 10001 --gid 10001 --no-create-home --shell /usr/sbin/nologin topovox
COPY --from=build /out/bin/ /usr/local/bin/
COPY --from=build /out/lib/topovox/ /usr/local/lib/topovox/
RUN if [ "$TOPOVOX_IMAGE_WRITERS" != 1 ]; then rm -rf /usr/local/lib/topovox; fi
USER 10001:10001
# The server's own limits, as environment (topovox-server reads TOPOVOX_SERVER_<FLAG>); the
# Kubernetes resources in docker/k8s/ are sized from these values.
ENV TOPOVOX_SERVER_LISTEN=0.0.0.0:50051 \
    TOPOVOX_SERVER_THREADS=2 \
    TOPOVOX_SERVER_MAX_JOBS=2 \
    TOPOVOX_SERVER_MAX_QUEUED=4 \
    TOPOVOX_SERVER_MAX_MESSAGE_MIB=64 \
    TOPOVOX_SERVER_MEMORY_BUDGET_MIB=1536 \
    TOPOVOX_SERVER_CACHE_MIB=512 \
    TOPOVOX_SERVER_MAX_CONNECTION_AGE_SECONDS=300 \
    TOPOVOX_SERVER_INSECURE=1
EXPOSE 50051
# `topovox health` without --server asks where the server listens in this environment
# (TOPOVOX_SERVER_LISTEN / _PORT, a wildcard host as loopback), so another port stays healthy.
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["topovox", "health", "--timeout", "2"]
ENTRYPOINT ["topovox-server"]
