# shellcheck shell=bash
# A throwaway PostgreSQL server for CI's `cargo test`. Meant to be sourced
# (`source scripts/ci/postgres.sh` in .ci/run), not run:
#
#   - installs Debian's `postgresql` with apt when no server programs are
#     found (sudo when not root);
#   - initdb (trust auth, user postgres, UTF8) into a new temp dir
#     /tmp/gyrocast-pg-ci.XXXX, as the `postgres` user when running as root
#     (initdb refuses root);
#   - starts it with pg_ctl on a free port of 127.0.0.1 (fsync off);
#   - exports GYROCAST_TEST_POSTGRES_URL=postgres://postgres@127.0.0.1:PORT,
#     GYROCAST_REQUIRE_POSTGRES=1 (the tests then fail instead of skipping)
#     and GYROCAST_PG_BIN (where psql is);
#   - sets an EXIT trap (replacing any earlier one) that stops the server
#     (pg_ctl -m fast stop) and removes the directory.
#
# Environment (optional): GYROCAST_PG_BIN, a directory with initdb and pg_ctl.
# Errors return 1 with a message (the caller's `set -e` then stops CI).

_gyrocast_pg_ci_find_bin() {
    local d v real
    if [[ -n "${GYROCAST_PG_BIN:-}" ]]; then
        [[ -x "$GYROCAST_PG_BIN/initdb" && -x "$GYROCAST_PG_BIN/pg_ctl" ]] && echo "$GYROCAST_PG_BIN"
        return 0
    fi
    # Newest /usr/lib/postgresql/<version>/bin (Debian's layout).
    for v in $(ls /usr/lib/postgresql 2>/dev/null | sort -V -r); do
        d="/usr/lib/postgresql/$v/bin"
        if [[ -x "$d/initdb" && -x "$d/pg_ctl" ]]; then
            echo "$d"
            return 0
        fi
    done
    if d="$(command -v initdb 2>/dev/null)"; then
        real="$(dirname "$(readlink -f "$d")")"
        if [[ -x "$real/pg_ctl" ]]; then echo "$real"; return 0; fi
        d="$(dirname "$d")"
        if [[ -x "$d/pg_ctl" ]]; then echo "$d"; return 0; fi
    fi
    return 0
}

_gyrocast_pg_ci_free_port() {
    if command -v python3 >/dev/null 2>&1; then
        python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
        return
    fi
    local port
    for ((port = 15432 + RANDOM % 2000; port < 65000; port++)); do
        # Connection refused: nothing listens there.
        if ! (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
            echo "$port"
            return
        fi
    done
    return 1
}

# Runs a command as the postgres user when we are root, else as ourselves.
_gyrocast_pg_ci_as_pg() {
    if [[ "$(id -u)" == 0 ]]; then
        runuser -u postgres -- "$@"
    else
        "$@"
    fi
}

_gyrocast_pg_ci_stop() {
    [[ -n "${_GYROCAST_PG_CI_DIR:-}" ]] || return 0
    if [[ -f "$_GYROCAST_PG_CI_DIR/data/postmaster.pid" ]]; then
        (cd "$_GYROCAST_PG_CI_DIR" && _gyrocast_pg_ci_as_pg "$_GYROCAST_PG_CI_BIN/pg_ctl" \
            -D "$_GYROCAST_PG_CI_DIR/data" -m fast -w stop >/dev/null) ||
            echo "postgres.sh: pg_ctl stop failed (data dir $_GYROCAST_PG_CI_DIR/data)" >&2
    fi
    rm -rf "$_GYROCAST_PG_CI_DIR"
    _GYROCAST_PG_CI_DIR=""
}

_gyrocast_pg_ci_start() {
    local bin sudo dir port try
    bin="$(_gyrocast_pg_ci_find_bin)"
    if [[ -z "$bin" && -n "${GYROCAST_PG_BIN:-}" ]]; then
        echo "postgres.sh: no initdb and pg_ctl in GYROCAST_PG_BIN=$GYROCAST_PG_BIN" >&2
        return 1
    fi
    if [[ -z "$bin" ]]; then
        echo "postgres.sh: installing postgresql with apt" >&2
        sudo=""
        [[ "$(id -u)" != 0 ]] && sudo="sudo"
        $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null || return 1
        $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >/dev/null || return 1
        bin="$(_gyrocast_pg_ci_find_bin)"
        if [[ -z "$bin" ]]; then
            echo "postgres.sh: postgresql installed but no initdb/pg_ctl in /usr/lib/postgresql/*/bin" >&2
            return 1
        fi
    fi
    if [[ "$(id -u)" == 0 ]] && ! id postgres >/dev/null 2>&1; then
        echo "postgres.sh: running as root (initdb refuses root) and there is no postgres user" >&2
        return 1
    fi

    # /tmp: the postgres user must reach it (TMPDIR may be under /root).
    dir="$(mktemp -d /tmp/gyrocast-pg-ci.XXXX)" || return 1
    _GYROCAST_PG_CI_DIR="$dir"
    _GYROCAST_PG_CI_BIN="$bin"
    trap _gyrocast_pg_ci_stop EXIT
    if [[ "$(id -u)" == 0 ]]; then
        chown postgres: "$dir" || return 1
    fi

    # cd: the postgres user may not be allowed into the caller's directory.
    if ! (cd "$dir" && _gyrocast_pg_ci_as_pg "$bin/initdb" -D "$dir/data" -U postgres \
        --auth=trust --no-sync --encoding=UTF8 --no-locale >"$dir/initdb.log" 2>&1); then
        echo "postgres.sh: $bin/initdb -D $dir/data failed:" >&2
        cat "$dir/initdb.log" >&2
        return 1
    fi

    # Three tries: another process may take the port before the server binds it.
    for try in 1 2 3; do
        port="$(_gyrocast_pg_ci_free_port)" || { echo "postgres.sh: no free port" >&2; return 1; }
        if (cd "$dir" && _gyrocast_pg_ci_as_pg "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" \
            -o "-p $port -k $dir -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=500" \
            -w -t 60 start >/dev/null); then
            export GYROCAST_TEST_POSTGRES_URL="postgres://postgres@127.0.0.1:$port"
            export GYROCAST_REQUIRE_POSTGRES=1
            export GYROCAST_PG_BIN="$bin"
            echo "postgres.sh: PostgreSQL $("$bin/pg_ctl" --version | awk '{print $3}') at $GYROCAST_TEST_POSTGRES_URL (data $dir/data)" >&2
            return 0
        fi
        echo "postgres.sh: pg_ctl start on port $port failed (try $try); server log:" >&2
        tail -n 20 "$dir/server.log" >&2 || true
    done
    return 1
}

_gyrocast_pg_ci_start
