//! A node's in-memory copy of the forecast-cache rows the fleet view
//! ranks, one copy per (coefficient, model), kept current by the data
//! generations.
//!
//! Reading every cached forecast of a large fleet costs far more than
//! ranking it: at 10 000 gyros x 3 axes the rows carry about 58 MB of
//! forecast paths, and one query with its decoding takes 0.5-0.8 s on
//! either backend. A fleet changes a few gyros at a time, so a copy is
//! read whole once and then, on each request, only the serials whose
//! generation moved since the copy's are read again. Every write of a
//! serial's forecasts moves its generation in the same transaction
//! (PostgreSQL) or right after the commit (SQLite), so a request never
//! ranks rows older than those it could have read from the database at
//! its start.
//!
//! Memory: about 2 KB per gyro axis and copy (two 120-step paths of f64),
//! 60 MB at 10 000 gyros; a node keeps at most [`COPIES`] copies, the
//! least recently asked one dropped first.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::fit::Term;
use crate::grey::Model;
use crate::storage::{FleetRow, Store, StoreError};

/// Copies a node keeps: the dashboard asks for one coefficient and model
/// at a time, a LIMS for a few.
pub const COPIES: usize = 4;

/// Above this many changed serials one query of the whole copy is cheaper
/// than lists of serials.
const RELOAD_WHOLE_ABOVE: usize = 2000;
/// Serials per reload query.
const SERIALS_PER_QUERY: usize = 500;

/// The copies of one node.
#[derive(Default)]
pub struct FleetCopies {
    copies: Mutex<Vec<Arc<Copy>>>,
    /// Ticks of use, to find the least recently asked copy.
    clock: AtomicU64,
}

struct Copy {
    term: Term,
    model: Model,
    last_used: AtomicU64,
    /// Held while a request brings the copy up to date, so that concurrent
    /// requests read the database once.
    state: tokio::sync::Mutex<CopyState>,
}

#[derive(Default)]
struct CopyState {
    /// The store's generation the copy was read at; `None` until read.
    generation: Option<u64>,
    /// Rows by serial, each serial's by axis: the ranking's tie order.
    by_serial: BTreeMap<String, Vec<Arc<FleetRow>>>,
}

impl FleetCopies {
    /// Every cached forecast of `term` and `model`, as current as the
    /// database at the start of the call, in (serial, axis) order.
    pub async fn rows(
        &self,
        store: &Store,
        term: Term,
        model: Model,
    ) -> Result<Vec<Arc<FleetRow>>, StoreError> {
        let copy = self.copy_of(term, model);
        let mut state = copy.state.lock().await;
        // Read before any rows: a change committed meanwhile is then read
        // again next time, never missed.
        let now = store.generation().await?;
        match state.generation {
            Some(at) if at == now => {}
            Some(at) if at < now => {
                let changed = store.serials_changed_since(at).await?;
                if changed.len() > RELOAD_WHOLE_ABOVE {
                    state.reload_whole(store, term, model).await?;
                } else {
                    state.reload_serials(store, term, model, &changed).await?;
                }
            }
            // Never read, or a store whose counters went back (a new
            // database behind the same URL).
            _ => state.reload_whole(store, term, model).await?,
        }
        state.generation = Some(now);
        Ok(state.by_serial.values().flatten().cloned().collect())
    }

    fn copy_of(&self, term: Term, model: Model) -> Arc<Copy> {
        let tick = self.clock.fetch_add(1, Ordering::Relaxed);
        let mut copies = self.copies.lock().unwrap_or_else(|p| p.into_inner());
        let copy = match copies.iter().find(|c| c.term == term && c.model == model) {
            Some(c) => c.clone(),
            None => {
                if copies.len() >= COPIES
                    && let Some(oldest) = copies
                        .iter()
                        .enumerate()
                        .min_by_key(|(_, c)| c.last_used.load(Ordering::Relaxed))
                        .map(|(i, _)| i)
                {
                    copies.swap_remove(oldest);
                }
                let c = Arc::new(Copy {
                    term,
                    model,
                    last_used: AtomicU64::new(tick),
                    state: tokio::sync::Mutex::default(),
                });
                copies.push(c.clone());
                c
            }
        };
        copy.last_used.store(tick, Ordering::Relaxed);
        copy
    }
}

impl CopyState {
    async fn reload_whole(
        &mut self,
        store: &Store,
        term: Term,
        model: Model,
    ) -> Result<(), StoreError> {
        let rows = store.fleet(term, model).await?;
        self.by_serial.clear();
        self.insert(rows);
        Ok(())
    }

    async fn reload_serials(
        &mut self,
        store: &Store,
        term: Term,
        model: Model,
        serials: &[String],
    ) -> Result<(), StoreError> {
        for chunk in serials.chunks(SERIALS_PER_QUERY) {
            let rows = store.fleet_of_serials(term, model, chunk).await?;
            // A serial without rows now (its forecasts were dropped) leaves
            // the copy too.
            for serial in chunk {
                self.by_serial.remove(serial);
            }
            self.insert(rows);
        }
        Ok(())
    }

    fn insert(&mut self, rows: Vec<FleetRow>) {
        for row in rows {
            let axes = self.by_serial.entry(row.serial.clone()).or_default();
            let at = axes.partition_point(|r| r.axis < row.axis);
            axes.insert(at, Arc::new(row));
        }
    }
}

impl std::fmt::Debug for FleetCopies {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let copies = self.copies.lock().unwrap_or_else(|p| p.into_inner());
        f.debug_list()
            .entries(copies.iter().map(|c| (c.term, c.model)))
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::storage::StoredForecast;

    fn forecast(serial: &str, axis: &str, model: Model, latest: f64) -> StoredForecast {
        StoredForecast {
            serial: serial.into(),
            axis: axis.into(),
            coefficient: Term::N,
            model,
            latest,
            at_horizon: Some(latest),
            a: None,
            grade: None,
            horizon: 2,
            path: vec![latest, latest],
            path_sd: None,
            chosen_model: None,
        }
    }

    async fn store_with(serials: &[&str]) -> (tempfile::TempDir, Store) {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("copy.db").display());
        let store = Store::open(&url).await.unwrap();
        for s in serials {
            sqlx::query("INSERT INTO gyros (serial, created_us) VALUES ($1, 0)")
                .bind(*s)
                .execute(store.pool())
                .await
                .unwrap();
        }
        (dir, store)
    }

    fn seen(rows: &[Arc<FleetRow>]) -> Vec<(String, String, f64)> {
        rows.iter()
            .map(|r| (r.serial.clone(), r.axis.clone(), r.latest))
            .collect()
    }

    fn rows_of(v: &[(&str, &str, f64)]) -> Vec<(String, String, f64)> {
        v.iter()
            .map(|(s, a, l)| (s.to_string(), a.to_string(), *l))
            .collect()
    }

    #[tokio::test]
    async fn the_copy_follows_every_write_and_keeps_serial_then_axis_order() {
        let (_dir, store) = store_with(&["B", "A"]).await;
        let copies = FleetCopies::default();
        let auto = Model::Auto;
        store
            .replace_forecasts(
                "B",
                &[forecast("B", "y", auto, 1.0), forecast("B", "x", auto, 2.0)],
            )
            .await
            .unwrap();
        let rows = copies.rows(&store, Term::N, auto).await.unwrap();
        assert_eq!(seen(&rows), rows_of(&[("B", "x", 2.0), ("B", "y", 1.0)]));

        // A new serial, and a changed one, after the copy was read.
        store
            .replace_forecasts("A", &[forecast("A", "x", auto, 3.0)])
            .await
            .unwrap();
        store
            .replace_forecasts("B", &[forecast("B", "x", auto, 4.0)])
            .await
            .unwrap();
        let rows = copies.rows(&store, Term::N, auto).await.unwrap();
        assert_eq!(seen(&rows), rows_of(&[("A", "x", 3.0), ("B", "x", 4.0)]));

        // A serial whose forecasts are all gone leaves the copy; rows of
        // another model never enter it.
        store.replace_forecasts("A", &[]).await.unwrap();
        store
            .replace_forecasts("B", &[forecast("B", "x", Model::Classic, 5.0)])
            .await
            .unwrap();
        assert!(copies.rows(&store, Term::N, auto).await.unwrap().is_empty());
        let classic = copies.rows(&store, Term::N, Model::Classic).await.unwrap();
        assert_eq!(seen(&classic), rows_of(&[("B", "x", 5.0)]));
    }

    #[tokio::test]
    async fn at_most_copies_are_kept_and_an_evicted_one_is_read_again() {
        let (_dir, store) = store_with(&["A"]).await;
        let copies = FleetCopies::default();
        store
            .replace_forecasts("A", &[forecast("A", "x", Model::Auto, 1.0)])
            .await
            .unwrap();
        let asked = [Term::Q, Term::N, Term::B, Term::K, Term::R];
        for term in asked {
            copies.rows(&store, term, Model::Auto).await.unwrap();
        }
        let kept = |copies: &FleetCopies| -> Vec<Term> {
            let mut t: Vec<Term> = copies
                .copies
                .lock()
                .unwrap()
                .iter()
                .map(|c| c.term)
                .collect();
            t.sort_by_key(|t| t.name());
            t
        };
        // Q, the least recently asked, made room for R.
        assert_eq!(kept(&copies), [Term::B, Term::K, Term::N, Term::R]);
        // Asked again, it is read afresh, and N (now the oldest) goes.
        let rows = copies.rows(&store, Term::Q, Model::Auto).await.unwrap();
        assert!(rows.is_empty(), "A has no cached Q forecast");
        assert_eq!(kept(&copies), [Term::B, Term::K, Term::Q, Term::R]);
        let rows = copies.rows(&store, Term::N, Model::Auto).await.unwrap();
        assert_eq!(seen(&rows), rows_of(&[("A", "x", 1.0)]));
    }
}
