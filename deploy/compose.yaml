# Two pto-server replicas sharing one PostgreSQL, and a one-shot client running the CLI demo
# across them (deploy/README.md, "Compose"): the scene is stored through replica a, planned
# through replica b, and the job listed through a.
#   deploy/build-image.sh && podman-compose -f deploy/compose.yaml up --no-build
#   docker compose -f deploy/compose.yaml up --build            (with a registry: deploy/Containerfile)
# PostgreSQL comes from the postgres:15 image of a registry. compose.standalone.yaml is one
# replica without a database.
name: pto

x-replica: &replica
  image: localhost/pto-server:dev
  build:
    context: ..
    dockerfile: deploy/Containerfile
  depends_on:
    database:
      condition: service_healthy
  environment: &replica-environment
    PTO_WORKERS: "2"
    PTO_LOG_FORMAT: json
    PTO_DATA_DIR: ""   # the store is the database (--data-dir and --database-url exclude each other)
    PTO_DATABASE_URL: postgresql://pto:pto-demo@database:5432/pto
  tmpfs: [/var/lib/pto]   # the image's VOLUME, unused here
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

services:
  database:
    image: docker.io/library/postgres:15
    environment:
      POSTGRES_USER: pto
      POSTGRES_PASSWORD: pto-demo   # a demo password: change it (and the URLs above) for real use
      POSTGRES_DB: pto
    volumes:
      - pto-database:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "pto", "-d", "pto"]
      interval: 2s
      timeout: 5s
      retries: 30
    stop_grace_period: 60s
    restart: unless-stopped

  server-a:
    <<: *replica
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9090:9090"

  server-b:
    <<: *replica
    ports:
      - "127.0.0.1:50052:50051"
      - "127.0.0.1:9091:9090"

  demo:
    image: localhost/pto-server:dev
    container_name: pto-demo
    depends_on:
      server-a:
        condition: service_healthy
      server-b:
        condition: service_healthy
    environment:
      PTO_DATA_DIR: ""
    tmpfs: [/var/lib/pto]
    ulimits:
      nofile: {soft: 1024, hard: 1024}
      nproc: {soft: 1024, hard: 1024}
    entrypoint: ["/bin/sh", "-c"]
    # Waits (at most 60 s) for both replicas too, where compose does not honour the conditions.
    command:
      - |
        set -e
        for s in server-a:50051 server-b:50051; do
          tries=0
          until pto --server "$$s" --timeout 2 health; do
            tries=$$((tries + 1)); [ "$$tries" -lt 60 ] || exit 3; sleep 1
          done
        done
        pto --server server-a:50051 scene put /usr/share/pto/scenes/doors.json
        pto --server server-b:50051 plan --scene doors --time 5s --out /tmp/doors_tree.json --picture /tmp/doors.svg
        pto render /usr/share/pto/scenes/doors.json /tmp/doors_tree.json -o /tmp/doors.png
        pto --server server-a:50051 job ls
    restart: "no"

volumes:
  pto-database:
