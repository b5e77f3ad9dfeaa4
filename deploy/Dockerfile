# One image for the api, the coordinator and the workers (the command picks the role).
#   docker build -f deploy/Dockerfile -t msk-opt .
# The C core is compiled here, at build time, against the mujoco wheel's headers, so a
# container never needs a compiler and every replica runs the same binary.
FROM python:3.11-slim-bookworm AS build
RUN apt-get update && apt-get install -y --no-install-recommends gcc libc6-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY pyproject.toml README.md constraints.txt ./
COPY model model
COPY services services
COPY worker worker
COPY api api
COPY web web
COPY cli cli
COPY pyapi pyapi
RUN python -m venv /opt/msk/venv \
    && /opt/msk/venv/bin/pip install --no-cache-dir -c constraints.txt '.[monitoring]'
ENV MSK_NATIVE_CACHE=/opt/msk/native
RUN /opt/msk/venv/bin/python -c "from msk_model import native; print(native.build())"

FROM python:3.11-slim-bookworm
# gcc is not needed at run time: the core is prebuilt in MSK_NATIVE_CACHE
COPY --from=build /opt/msk /opt/msk
ENV PATH=/opt/msk/venv/bin:$PATH \
    MSK_NATIVE_CACHE=/opt/msk/native \
    PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1
# the native cache must be writable by its user, or msk_model looks elsewhere and recompiles
RUN useradd --create-home --uid 10001 msk && chown -R msk:msk /opt/msk/native \
    && mkdir -p /var/lib/msk/runs && chown -R msk:msk /var/lib/msk
USER msk
WORKDIR /home/msk
# the default role; compose and the chart say which one each container plays
CMD ["msk", "worker"]
