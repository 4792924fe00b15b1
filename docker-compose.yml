# The API and three worker replicas sharing one data volume (SQLite in WAL mode: the
# volume must be a local one, on the same host as every container).
services:
  api:
    build: .
    image: armsynth:latest
    # open (no API keys) inside the compose network, published on the host's loopback
    # only; to serve beyond this host, create keys (docker compose run --rm api armsynth
    # keys create --tenant NAME), drop --insecure and publish the port as you need
    command: ["armsynth", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0",
              "--insecure"]
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      ARMSYNTH_DATA_DIR: /data
    volumes:
      - armsynth-data:/data
    restart: unless-stopped

  worker:
    image: armsynth:latest
    command: ["armsynth", "worker", "--concurrency", "1", "--data-dir", "/data"]
    environment:
      ARMSYNTH_DATA_DIR: /data
    volumes:
      - armsynth-data:/data
    depends_on:
      api:
        condition: service_healthy
    deploy:
      replicas: 3
    # the first SIGTERM hands the running job back; give it time before SIGKILL
    stop_grace_period: 30s
    healthcheck:
      disable: true
    restart: unless-stopped

volumes:
  armsynth-data:
