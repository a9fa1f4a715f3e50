# gyrocast scaled out: one PostgreSQL, two API nodes behind a load
# balancer (not included: any HTTP balancer works, e.g. nginx or HAProxy
# round-robin to api-1:8080 and api-2:8080), and two analysis workers.
#
#   docker build -t gyrocast .
#   docker compose -f deploy/docker-compose.yml up -d db
#   docker compose -f deploy/docker-compose.yml run --rm api-1 \
#       keys create --role admin --label ops     # the first key, shown once
#   docker compose -f deploy/docker-compose.yml up -d
#   docker compose -f deploy/docker-compose.yml up -d --scale worker=4
#
# This file is an example: it was written for, not run on, the development
# machine (no Docker there). Change the password before using it.

services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: gyrocast
      POSTGRES_PASSWORD: change-me
      POSTGRES_DB: gyrocast
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "gyrocast"]
      interval: 2s
      retries: 30

  api-1: &api
    image: gyrocast
    command: ["serve", "--workers", "0"]
    environment:
      GYROCAST_ADDR: 0.0.0.0:8080
      GYROCAST_DB: postgres://gyrocast:change-me@db/gyrocast
    ports:
      - "8081:8080"
    depends_on:
      db:
        condition: service_healthy

  api-2:
    <<: *api
    ports:
      - "8082:8080"

  worker:
    image: gyrocast
    command: ["worker", "--threads", "4"]
    # The image's health check asks HTTP; a worker serves none.
    healthcheck:
      disable: true
    environment:
      GYROCAST_DB: postgres://gyrocast:change-me@db/gyrocast
    depends_on:
      db:
        condition: service_healthy

volumes:
  pgdata:
