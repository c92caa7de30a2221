# Multi-stage build of gwrl on Debian 12. The build stage runs the same steps as ./run.sh
# (tools/setup.sh: Debian packages, deb-src entries; CMake fetches and verifies cpp-httplib's
# source package) and links gwrl fully statically; the runtime stage is that one file.
FROM debian:12 AS build
WORKDIR /src
COPY . .
# GWRL_NATIVE=OFF: an image may run on another CPU than the one that built it.
RUN bash -euo pipefail -c '\
  source tools/setup.sh; \
  gwrl_install_packages "${GWRL_BUILD_PACKAGES[@]}"; \
  gwrl_enable_deb_src; \
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DGWRL_BUILD_TESTS=OFF -DGWRL_NATIVE=OFF; \
  cmake --build build -j"$(nproc)"; \
  if readelf -l build/bin/gwrl | grep -q "program interpreter"; then \
    echo "gwrl is not static (see the configure output above)" >&2; exit 1; fi; \
  mkdir -p /rootfs/data; \
  cp build/bin/gwrl /rootfs/gwrl'

# Nothing but the static binary and the data directory (a volume): no shell, no libraries.
FROM scratch AS runtime
COPY --from=build /rootfs/ /
WORKDIR /data
VOLUME /data
EXPOSE 8080
ENTRYPOINT ["/gwrl", "serve", "--host", "0.0.0.0", "--data", "/data"]
