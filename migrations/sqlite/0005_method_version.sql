-- Every stored result says which analysis method produced it, and a term
-- the data cannot resolve is stored as NULL instead of 0.
-- Results written before this migration came from method version 1.

ALTER TABLE runs ADD COLUMN method_version INTEGER;
UPDATE runs SET method_version = 1 WHERE analysis_json IS NOT NULL;

CREATE TABLE frames_new (
    run_id          INTEGER NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
    axis            TEXT NOT NULL,
    frame_index     INTEGER NOT NULL,
    start_s         REAL NOT NULL,
    end_s           REAL NOT NULL,
    t_us            INTEGER NOT NULL,
    -- NULL: the term was not resolved in this frame.
    q               REAL,
    n               REAL,
    b               REAL,
    k               REAL,
    r               REAL,
    method_version  INTEGER NOT NULL,
    PRIMARY KEY (run_id, axis, frame_index)
);
INSERT INTO frames_new (run_id, axis, frame_index, start_s, end_s, t_us, q, n, b, k, r, method_version)
    SELECT run_id, axis, frame_index, start_s, end_s, t_us, q, n, b, k, r, 1 FROM frames;
DROP TABLE frames;
ALTER TABLE frames_new RENAME TO frames;
CREATE INDEX frames_time ON frames(run_id, t_us);
