-- gyrocast schema: gyros, their recorded runs (with raw samples), the
-- durable job queue, per-frame coefficients and cached forecasts.
-- Times are integer microseconds since the Unix epoch (UTC).

CREATE TABLE gyros (
    serial      TEXT PRIMARY KEY NOT NULL,
    created_us  INTEGER NOT NULL
);

CREATE TABLE batches (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    created_us  INTEGER NOT NULL
);

CREATE TABLE runs (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    serial           TEXT NOT NULL REFERENCES gyros(serial),
    sha256           TEXT NOT NULL,
    idempotency_key  TEXT,
    label            TEXT,
    sample_rate_hz   REAL NOT NULL,
    n_samples        INTEGER NOT NULL,
    axes_json        TEXT NOT NULL,
    input_kind       TEXT NOT NULL,
    unit             TEXT NOT NULL,
    format           TEXT NOT NULL,
    scale            REAL NOT NULL,
    frame_s          REAL NOT NULL,
    signal           TEXT NOT NULL,
    -- Samples in the internal scale (deg/h or arcsec), f64 little-endian,
    -- axis after axis: kept so a run can be analysed again.
    samples          BLOB NOT NULL,
    body_bytes       INTEGER NOT NULL,
    started_us       INTEGER NOT NULL,
    created_us       INTEGER NOT NULL,
    -- The analysis JSON of the last successful job.
    analysis_json    TEXT
);
CREATE UNIQUE INDEX runs_dedupe ON runs(serial, sha256);
CREATE UNIQUE INDEX runs_idempotency ON runs(serial, idempotency_key) WHERE idempotency_key IS NOT NULL;
CREATE INDEX runs_serial_started ON runs(serial, started_us);

CREATE TABLE jobs (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    run_id           INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    batch_id         INTEGER REFERENCES batches(id),
    status           TEXT NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'canceled')),
    params_json      TEXT NOT NULL,
    progress         REAL NOT NULL DEFAULT 0,
    attempts         INTEGER NOT NULL DEFAULT 0,
    max_attempts     INTEGER NOT NULL,
    -- Attempts cut short by a crash of the whole process (not counted in
    -- attempts, but capped so a job that kills the process cannot loop).
    interruptions    INTEGER NOT NULL DEFAULT 0,
    error_json       TEXT,
    lease_owner      TEXT,
    lease_until_us   INTEGER,
    created_us       INTEGER NOT NULL,
    started_us       INTEGER,
    finished_us      INTEGER
);
CREATE INDEX jobs_claim ON jobs(status, id);
CREATE INDEX jobs_run ON jobs(run_id);
CREATE INDEX jobs_batch ON jobs(batch_id);

CREATE TABLE frames (
    run_id       INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    axis         TEXT NOT NULL,
    frame_index  INTEGER NOT NULL,
    start_s      REAL NOT NULL,
    end_s        REAL NOT NULL,
    t_us         INTEGER NOT NULL,
    q            REAL NOT NULL,
    n            REAL NOT NULL,
    b            REAL NOT NULL,
    k            REAL NOT NULL,
    r            REAL NOT NULL,
    PRIMARY KEY (run_id, axis, frame_index)
);
CREATE INDEX frames_time ON frames(run_id, t_us);

CREATE TABLE forecasts (
    serial       TEXT NOT NULL REFERENCES gyros(serial) ON DELETE CASCADE,
    axis         TEXT NOT NULL,
    coefficient  TEXT NOT NULL,
    model        TEXT NOT NULL,
    latest       REAL NOT NULL,
    at_horizon   REAL,
    a            REAL,
    grade        INTEGER,
    horizon      INTEGER NOT NULL,
    -- The forecast path, `horizon` values, f64 little-endian.
    path         BLOB NOT NULL,
    updated_us   INTEGER NOT NULL,
    PRIMARY KEY (serial, axis, coefficient, model)
);
CREATE INDEX forecasts_fleet ON forecasts(coefficient, model, axis);
