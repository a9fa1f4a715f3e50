-- Webhook hardening: each delivery knows its target (host:port), so the
-- sender can cap concurrency per receiver and skip a saturated one in the
-- query; each attempt keeps the class of its outcome ("2xx" ... "5xx",
-- "timeout", "connect", "refused-by-policy", "error"), which is what keys
-- without the admin role are shown. Rows from before stay NULL: targets
-- are filled in by the sender at start, classes derived when read.

ALTER TABLE deliveries ADD COLUMN target TEXT;
ALTER TABLE delivery_attempts ADD COLUMN class TEXT;
