-- Forecast answers computed when a gyro's history changes: for each axis,
-- coefficient and model (auto, classic, improved), the report of the
-- default request (no holdout, the default horizon), so that such a GET
-- reads one row instead of fitting a model and bootstrapping its intervals.
-- `inputs` is a digest of the history, the request and the forecast method
-- the report was computed from; a reader whose history has another digest
-- computes the forecast itself, so a stale row is never served.

CREATE TABLE forecast_reports (
    serial       TEXT NOT NULL REFERENCES gyros(serial) ON DELETE CASCADE,
    axis         TEXT NOT NULL,
    coefficient  TEXT NOT NULL,
    model        TEXT NOT NULL,
    inputs       TEXT NOT NULL,
    -- The report as JSON.
    report       TEXT NOT NULL,
    PRIMARY KEY (serial, axis, coefficient, model)
);
