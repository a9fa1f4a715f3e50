-- Webhook deliveries are claimed with a lease, as jobs are, so that when
-- several nodes send deliveries (PostgreSQL) each attempt is made by one
-- of them. A lease that runs out (its node died mid-send) frees the
-- delivery for another attempt.

ALTER TABLE deliveries ADD COLUMN lease_owner TEXT;
ALTER TABLE deliveries ADD COLUMN lease_until_us INTEGER;
