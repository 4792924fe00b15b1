# armsynth: the API and workers in one image (the command chooses which).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    ARMSYNTH_DATA_DIR=/data \
    NUMBA_CACHE_DIR=/home/armsynth/.cache/numba

RUN useradd --create-home --uid 10001 armsynth \
    && mkdir -p /data \
    && chown armsynth:armsynth /data

WORKDIR /app
COPY pyproject.toml constraints.txt README.md ./
COPY core ./core
COPY service ./service
COPY jobs ./jobs
COPY worker ./worker
COPY parts_catalog ./parts_catalog
COPY examples ./examples
RUN pip install --no-cache-dir -c constraints.txt .

USER armsynth
# the IK kernels compiled once, into numba's cache, not by each worker's first job
RUN cd /tmp && python -m core.kinematics.lm_kernel  # (from /tmp: the installed package, not /app)
VOLUME ["/data"]
EXPOSE 8000
HEALTHCHECK --interval=15s --timeout=3s --start-period=20s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; sys.exit(urllib.request.urlopen('http://127.0.0.1:8000/readyz', timeout=2).status != 200)"]

# The API alone; workers run as their own service (see docker-compose.yml). Bound to
# every interface it needs API keys (armsynth keys create) or --insecure.
CMD ["armsynth", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0"]
