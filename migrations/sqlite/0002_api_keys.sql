-- API keys: only the SHA-256 of each key is kept. Keys are revoked, never
-- deleted, so "a key exists" (and with it, "keys are required") never
-- silently turns back off.

CREATE TABLE api_keys (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    role        TEXT NOT NULL CHECK (role IN ('read', 'write', 'admin')),
    label       TEXT,
    sha256      BLOB NOT NULL,
    created_us  INTEGER NOT NULL,
    revoked_us  INTEGER
);
