# PostgreSQL, the API and workers that scale: docker compose up --build --scale worker=N.
# The workers need nothing but the database URL (packages are stored in the database),
# so the same image and variable run workers on other hosts too.
#
# Without the db service, on one host, the embedded default serves as well: run the api
# with ARMSYNTH_DATA_DIR=/data on a local volume and --workers N, no database URL.
x-database: &database
  ARMSYNTH_DATABASE_URL: postgresql+psycopg://armsynth:armsynth@db:5432/armsynth

services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: armsynth
      POSTGRES_PASSWORD: armsynth  # reachable only inside the compose network
      POSTGRES_DB: armsynth
    volumes:
      - armsynth-db:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "armsynth", "-d", "armsynth"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  api:
    build: .
    image: armsynth:latest
    # open (no API keys) inside the compose network, published on the host's loopback
    # only; to serve beyond this host, create keys (docker compose run --rm api armsynth
    # keys create --tenant NAME), drop --insecure and publish the port as you need.
    # serve upgrades the database's schema on start.
    command: ["armsynth", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0",
              "--insecure"]
    ports:
      - "127.0.0.1:8000:8000"
    environment:
      <<: *database
    depends_on:
      db:
        condition: service_healthy
    restart: unless-stopped

  worker:
    image: armsynth:latest
    command: ["armsynth", "worker", "--concurrency", "1"]
    environment:
      <<: *database
    depends_on:
      api:
        condition: service_healthy  # the schema is upgraded
    deploy:
      replicas: 2  # docker compose up --scale worker=N sets N
    # the first SIGTERM hands the running job back; give it time before SIGKILL
    stop_grace_period: 30s
    healthcheck:
      disable: true
    restart: unless-stopped

volumes:
  armsynth-db:
