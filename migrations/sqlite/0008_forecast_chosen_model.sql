-- The model a cached model=auto forecast chose (mean, linear, shift,
-- classic or improved), so that the fleet view can say which one ranks each
-- gyro. For fixed models it equals `model`; NULL for rows cached before this
-- migration (the next job or reanalysis refreshes them).

ALTER TABLE forecasts ADD COLUMN chosen_model TEXT;
