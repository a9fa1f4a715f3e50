-- LIMS webhooks: an optional callback URL per job, the deployment's
-- signing secret, and durable deliveries with every attempt recorded.
-- A delivery row is written in the same transaction that makes its job
-- final, so a crash cannot lose it.

ALTER TABLE jobs ADD COLUMN callback_url TEXT;

-- Deployment-wide settings (e.g. the generated webhook secret).
CREATE TABLE settings (
    name   TEXT PRIMARY KEY NOT NULL,
    value  TEXT NOT NULL
);

CREATE TABLE deliveries (
    id               INTEGER PRIMARY KEY AUTOINCREMENT,
    -- Sent as X-Gyrocast-Delivery; the same on every retry.
    delivery_id      TEXT NOT NULL UNIQUE,
    job_id           INTEGER NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
    url              TEXT NOT NULL,
    event            TEXT NOT NULL,
    -- The exact bytes that are signed and sent, on every attempt.
    body             TEXT NOT NULL,
    state            TEXT NOT NULL CHECK (state IN ('pending', 'delivered', 'failed')),
    attempts         INTEGER NOT NULL DEFAULT 0,
    next_attempt_us  INTEGER NOT NULL,
    created_us       INTEGER NOT NULL,
    finished_us      INTEGER
);
CREATE INDEX deliveries_due ON deliveries(state, next_attempt_us);
CREATE UNIQUE INDEX deliveries_job_event ON deliveries(job_id, event);

CREATE TABLE delivery_attempts (
    delivery_id  INTEGER NOT NULL REFERENCES deliveries(id) ON DELETE CASCADE,
    attempt      INTEGER NOT NULL,
    at_us        INTEGER NOT NULL,
    -- The HTTP status, or NULL when no answer came (then `error` says why).
    http_status  INTEGER,
    error        TEXT,
    duration_ms  INTEGER NOT NULL,
    PRIMARY KEY (delivery_id, attempt)
);
