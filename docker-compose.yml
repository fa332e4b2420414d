# The PacingLab command line in a container: `docker compose run --rm pacinglab info /data/ride.fit`
# mounts ./data at /data. The web service, PostgreSQL and Redis join this file as they arrive.
services:
  pacinglab:
    build: .
    volumes:
      - ./data:/data
