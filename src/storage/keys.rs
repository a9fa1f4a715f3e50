//! API keys at rest: their SHA-256 digests, roles, labels and revocation
//! times. The key text itself is never written.

use sqlx::Row;

use super::{Store, StoreError, now_us};
use crate::auth::{ApiKey, Role};

/// A key as `gyrocast keys list` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyRecord {
    pub id: i64,
    pub role: Role,
    pub label: Option<String>,
    pub created_us: i64,
    pub revoked_us: Option<i64>,
}

/// What the HTTP layer needs to check a presented key.
#[derive(Debug, Clone)]
pub struct StoredKey {
    pub role: Role,
    pub sha256: Vec<u8>,
    pub revoked: bool,
}

fn parse_role(text: &str) -> Result<Role, StoreError> {
    text.parse()
        .map_err(|e: String| StoreError::Corrupt(format!("api_keys.role: {e}")))
}

fn key_record(row: &sqlx::any::AnyRow) -> Result<KeyRecord, StoreError> {
    Ok(KeyRecord {
        id: row.try_get("id")?,
        role: parse_role(row.try_get("role")?)?,
        label: row.try_get("label")?,
        created_us: row.try_get("created_us")?,
        revoked_us: row.try_get("revoked_us")?,
    })
}

impl Store {
    /// Makes a key; the returned [`ApiKey`] is the only copy of its text.
    pub async fn create_key(
        &self,
        role: Role,
        label: Option<&str>,
    ) -> Result<(KeyRecord, ApiKey), StoreError> {
        let now = now_us();
        let (_turn, mut tx) = self.begin_write().await?;
        // The id is part of the key, so the row comes first, with a digest
        // that no key has, and gets the real one in the same transaction.
        let id: i64 = sqlx::query_scalar(
            "INSERT INTO api_keys (role, label, sha256, created_us) \
             VALUES ($1, $2, $3, $4) RETURNING id",
        )
        .bind(role.as_str())
        .bind(label)
        .bind(&[0u8; 32][..])
        .bind(now)
        .fetch_one(&mut *tx)
        .await?;
        let key = ApiKey::generate(id).map_err(|e| StoreError::Corrupt(e.to_string()))?;
        sqlx::query("UPDATE api_keys SET sha256 = $1 WHERE id = $2")
            .bind(key.digest().as_slice())
            .bind(id)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        let record = KeyRecord {
            id,
            role,
            label: label.map(str::to_string),
            created_us: now,
            revoked_us: None,
        };
        Ok((record, key))
    }

    pub async fn list_keys(&self) -> Result<Vec<KeyRecord>, StoreError> {
        sqlx::query("SELECT id, role, label, created_us, revoked_us FROM api_keys ORDER BY id")
            .fetch_all(&self.reads)
            .await?
            .iter()
            .map(key_record)
            .collect()
    }

    /// Revokes a key; `None` when there is no such key. Revoking twice
    /// keeps the first time.
    pub async fn revoke_key(&self, id: i64) -> Result<Option<KeyRecord>, StoreError> {
        sqlx::query(
            "UPDATE api_keys SET revoked_us = COALESCE(revoked_us, $1) WHERE id = $2 \
             RETURNING id, role, label, created_us, revoked_us",
        )
        .bind(now_us())
        .bind(id)
        .fetch_optional(&self.pool)
        .await?
        .as_ref()
        .map(key_record)
        .transpose()
    }

    /// Keys ever made, revoked ones included: once this is not zero the
    /// service requires a key on every request.
    pub async fn key_count(&self) -> Result<i64, StoreError> {
        (self.shared.key_count)
            .read(&(), || async {
                Ok(sqlx::query_scalar("SELECT COUNT(*) FROM api_keys")
                    .fetch_one(&self.reads)
                    .await?)
            })
            .await
    }

    /// Keys that still work.
    pub async fn active_key_count(&self) -> Result<i64, StoreError> {
        Ok(
            sqlx::query_scalar("SELECT COUNT(*) FROM api_keys WHERE revoked_us IS NULL")
                .fetch_one(&self.reads)
                .await?,
        )
    }

    /// The key `id` as stored now (concurrent checks of one key share a
    /// query that starts after each of them, so a revocation counts from
    /// the next request on).
    pub async fn key(&self, id: i64) -> Result<Option<StoredKey>, StoreError> {
        (self.shared.keys)
            .read(&id, || self.key_uncoalesced(id))
            .await
    }

    async fn key_uncoalesced(&self, id: i64) -> Result<Option<StoredKey>, StoreError> {
        let row = sqlx::query("SELECT role, sha256, revoked_us FROM api_keys WHERE id = $1")
            .bind(id)
            .fetch_optional(&self.reads)
            .await?;
        row.map(|row| {
            Ok(StoredKey {
                role: parse_role(row.try_get("role")?)?,
                sha256: row.try_get("sha256")?,
                revoked: row.try_get::<Option<i64>, _>("revoked_us")?.is_some(),
            })
        })
        .transpose()
    }
}
