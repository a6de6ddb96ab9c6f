# mantafsi as a service; the data directory (SQLite database, results, admin token) is a volume.
#   docker compose -f docker/compose.yaml up -d
#   docker compose -f docker/compose.yaml exec mantafsi cat /data/token
services:
  mantafsi:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: mantafsi:latest
    command: ["serve", "--host", "0.0.0.0", "--port", "8080", "--data-dir", "/data"]
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - mantafsi-data:/data
    stop_signal: SIGTERM
    # Long enough for running jobs to reach their next time step and be re-queued.
    stop_grace_period: 2m
    restart: unless-stopped

volumes:
  mantafsi-data: {}
