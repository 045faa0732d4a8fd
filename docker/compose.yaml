# The teleoperation pair on one network: the server streams the synthetic operator, the client runs
# its 2 ms loop against it for C5G_DURATION_S seconds and writes its report to the `reports` volume.
#
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit --exit-code-from c5g-client
#
# Variables (all optional; see docker/README.md): TELEOP_PORT, TELEOP_MODE, TELEOP_RATE_HZ,
# C5G_DURATION_S, C5G_PERIOD_MS, C5G_INTERPOLATOR, C5G_PRIORITY.
name: comau-teleop

# One image for both services; the second build of it is entirely cached.
x-image: &image
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: comau-teleop:latest

services:
  teleop-server:
    <<: *image
    command:
      - teleop-server
      - --source=synthetic
      - --mode=${TELEOP_MODE:-joints}
      # All interfaces of the container: the client reaches it by service name on `teleop`.
      - --host=0.0.0.0
      - --port=5000
      - --rate=${TELEOP_RATE_HZ:-30}
      - --pace=realtime
      - --filter-window=20
      # The operator starts moving when the LPC is connected, as on the real cell.
      - --wait-clients=1
      # seq, frame and send times for the end-to-end latency join (one host, one monotonic clock).
      - --send-log=/out/send_log.txt
    ports:
      # Loopback of the host only: plain TCP, no authentication; widen it deliberately.
      - "127.0.0.1:${TELEOP_PORT:-5000}:5000"
    networks: [teleop]
    volumes:
      - reports:/out
    init: true
    stop_grace_period: 10s

  c5g-client:
    <<: *image
    depends_on:
      # Started, not "healthy": a connect-based health check would count as a client, and the
      # client reconnects with backoff until the server listens.
      teleop-server:
        condition: service_started
    command:
      - c5g-client
      - --host=teleop-server
      - --port=5000
      - --period-ms=${C5G_PERIOD_MS:-2}
      - --duration=${C5G_DURATION_S:-30}
      - --modality=absolute
      - --interpolator=${C5G_INTERPOLATOR:-ruckig}
      - --report=/out/report.json
      - --trajectory=/out/trajectory.csv
      - --realtime
      - --priority=${C5G_PRIORITY:-80}
      # /dev/cpu_dma_latency is not in a container unless mapped (see docker/README.md).
      - --no-dma-latency
    # The real-time set-up of the LPC: SCHED_FIFO up to 99 and mlockall without a memory limit.
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 99
      memlock: -1
    networks: [teleop]
    volumes:
      - reports:/out
    init: true
    stop_grace_period: 10s

networks:
  teleop:
    driver: bridge

volumes:
  reports:
