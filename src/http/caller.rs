//! Who is calling, as the key check found it ([`Caller`]), and when keys
//! are required ([`AuthPolicy`]). Plain data, shared by the key check, the
//! handlers that show more to the operator, and the app state.

use std::sync::atomic::AtomicBool;

use crate::auth::Role;

/// Who made a request, as the key check found it; in the request's
/// extensions past the key check (`auth::require_key`) (not on the open endpoints).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Caller {
    /// The key's role; `None` in keyless mode (no key exists and the
    /// server listens on loopback only), where anyone is the operator.
    pub role: Option<Role>,
}

impl Caller {
    /// True for the operator: an admin key, or anyone in keyless mode.
    pub fn is_operator(&self) -> bool {
        self.role.is_none_or(|r| r == Role::Admin)
    }
}

/// When keys are required.
#[derive(Debug, Default)]
pub struct AuthPolicy {
    /// Set when the server listens beyond loopback.
    pub always: bool,
    /// Latched once a key is seen to exist; keys are never deleted, so it
    /// never needs to go back.
    pub(super) keys_exist: AtomicBool,
}

impl AuthPolicy {
    pub fn new(always: bool) -> Self {
        AuthPolicy {
            always,
            keys_exist: AtomicBool::new(false),
        }
    }
}
