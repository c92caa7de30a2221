# Multi-stage build of gwrl on Debian 12: the build stage runs the same steps as ./run.sh
# (install the Debian packages, configure and build with CMake); the runtime stage keeps
# only the binary and the shared libraries it still needs (cpp-httplib and what it pulls in).
FROM debian:12 AS build
WORKDIR /src
COPY . .
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      ca-certificates cmake g++ make pkg-config libeigen3-dev libcpp-httplib-dev \
      nlohmann-json3-dev libstb-dev libsqlite3-dev libgtest-dev \
 && rm -rf /var/lib/apt/lists/*
# GWRL_NATIVE=OFF: an image may run on another CPU than the one that built it.
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DGWRL_BUILD_TESTS=OFF -DGWRL_NATIVE=OFF \
 && cmake --build build -j"$(nproc)"

FROM debian:12-slim AS runtime
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libcpp-httplib0.11 libgomp1 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/gwrl /usr/local/bin/gwrl
WORKDIR /data
VOLUME /data
EXPOSE 8080
ENTRYPOINT ["gwrl", "serve", "--host", "0.0.0.0", "--data", "/data"]
