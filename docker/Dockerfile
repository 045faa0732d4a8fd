# syntax=docker/dockerfile:1
# One image, two commands: `teleop-server` (the ROS-PC side) and `c5g-client` (the LPC side).
# Build from the repository root (the context must hold pyproject.toml and the packages):
#   docker build -f docker/Dockerfile -t comau-teleop .
# docker/Dockerfile.dockerignore keeps the virtual environment, git and run output out of the context.

ARG PYTHON_IMAGE=python:3.11-slim

# --- build: wheels for the project and every dependency, at the versions of uv.lock -------------
FROM ${PYTHON_IMAGE} AS build
# A C/C++ toolchain for any dependency without a wheel for this platform (pybullet builds from its
# source distribution where no manylinux wheel exists); it stays in this stage only.
RUN apt-get update \
    && apt-get install --yes --no-install-recommends build-essential \
    && rm -rf /var/lib/apt/lists/*
ENV PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_CACHE_DIR=1 PIP_ROOT_USER_ACTION=ignore
# The Makefile's uv (UV_VERSION there): it writes the lock's product dependencies (no extra) as a
# requirements file with hashes, which pip then fetches exactly; nothing is resolved here.
RUN pip install uv==0.13.15
WORKDIR /src
COPY . .
RUN uv export --frozen --no-emit-project --no-header --output-file /requirements.txt \
    && pip wheel --wheel-dir /wheels --require-hashes --requirement /requirements.txt \
    && pip wheel --wheel-dir /wheels --no-deps .

# --- runtime ------------------------------------------------------------------------------------
FROM ${PYTHON_IMAGE} AS runtime
# rt-tests: cyclictest, the reference row of `c5g-jitter` inside the container.
RUN apt-get update \
    && apt-get install --yes --no-install-recommends rt-tests \
    && rm -rf /var/lib/apt/lists/*
ENV PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_CACHE_DIR=1 PIP_ROOT_USER_ACTION=ignore
RUN --mount=type=bind,from=build,source=/wheels,target=/wheels \
    pip install --no-index --find-links=/wheels comau-teleop
# Not root: SCHED_FIFO and mlockall come from the rtprio and memlock limits the compose file sets,
# which let an unprivileged process use them. /out is where reports and logs go (a volume).
RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin teleop \
    && install --directory --owner=teleop /out
USER teleop
WORKDIR /home/teleop
ENV PYTHONUNBUFFERED=1 PYTHONDONTWRITEBYTECODE=1
# teleop-server's default port (the 57-byte packet stream).
EXPOSE 5000
CMD ["teleop-server", "--help"]
