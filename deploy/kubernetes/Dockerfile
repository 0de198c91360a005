# sdfc for render farms: the CPU backend (no GPU driver needed), and lavapipe for `--backend gpu`
# on nodes without one. Build from the repository root: docker build -f deploy/kubernetes/Dockerfile .
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release -p sdfc-cli

FROM debian:bookworm-slim
RUN apt-get update && apt-get install -y --no-install-recommends mesa-vulkan-drivers libvulkan1 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/sdfc /usr/local/bin/sdfc
ENTRYPOINT ["sdfc"]
