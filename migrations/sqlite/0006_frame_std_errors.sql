-- Each frame's coefficients with their standard errors, so that forecasts
-- can tell estimation noise from drift (prediction intervals, C against
-- the signal). NULL: not resolved, or written before this migration.

ALTER TABLE frames ADD COLUMN q_se REAL;
ALTER TABLE frames ADD COLUMN n_se REAL;
ALTER TABLE frames ADD COLUMN b_se REAL;
ALTER TABLE frames ADD COLUMN k_se REAL;
ALTER TABLE frames ADD COLUMN r_se REAL;
