-- The standard deviation of every cached forecast step, so that the fleet
-- view can rank by the probability of exceeding a threshold. NULL for rows
-- cached before this migration (the next job or reanalysis refreshes them).

ALTER TABLE forecasts ADD COLUMN path_sd BLOB;
