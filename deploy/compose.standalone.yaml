# One pto-server without a database and a one-shot client running the CLI demo against it
# (deploy/README.md; compose.yaml has two replicas sharing PostgreSQL):
#   deploy/build-image.sh && podman-compose -f deploy/compose.standalone.yaml up --no-build
#   docker compose -f deploy/compose.standalone.yaml up --build   (with a registry: deploy/Containerfile)
# The demo stores the doors scene, plans it for 5 s and writes doors_tree.json, doors.svg and
# doors.png in its /tmp: `podman cp pto-demo:/tmp/doors.png .` (also after it has exited).
name: pto-standalone

services:
  server:
    image: localhost/pto-server:dev
    build:
      context: ..
      dockerfile: deploy/Containerfile
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9090:9090"
    environment:
      PTO_WORKERS: "2"
      PTO_LOG_FORMAT: json
    volumes:
      - pto-data:/var/lib/pto
    ulimits:
      nofile: {soft: 1024, hard: 1024}
      nproc: {soft: 1024, hard: 1024}
    healthcheck:   # the image's command, checked more often
      test: ["CMD", "/usr/local/bin/pto", "--server", "127.0.0.1:50051", "--timeout", "3", "health"]
      interval: 5s
      timeout: 5s
      retries: 3
      start_period: 5s
    stop_grace_period: 20s   # longer than the server's --shutdown-grace (10 s)
    restart: unless-stopped

  demo:
    image: localhost/pto-server:dev
    container_name: pto-demo
    depends_on:
      server:
        condition: service_healthy
    environment:
      PTO_SERVER: server:50051
    tmpfs: [/var/lib/pto]   # instead of an anonymous volume for the image's VOLUME
    ulimits:
      nofile: {soft: 1024, hard: 1024}
      nproc: {soft: 1024, hard: 1024}
    entrypoint: ["/bin/sh", "-c"]
    # Waits (at most 60 s) for the server too, where compose does not honour the condition above.
    command:
      - |
        set -e
        tries=0
        until pto --timeout 2 health; do
          tries=$$((tries + 1)); [ "$$tries" -lt 60 ] || exit 3; sleep 1
        done
        pto scene put /usr/share/pto/scenes/doors.json
        pto plan --scene doors --time 5s --out /tmp/doors_tree.json --picture /tmp/doors.svg
        pto render /usr/share/pto/scenes/doors.json /tmp/doors_tree.json -o /tmp/doors.png
        pto scene ls
    restart: "no"

volumes:
  pto-data:
