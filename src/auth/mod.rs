//! API keys and roles, without I/O: the key format, its generation from
//! the operating system's random source, its SHA-256 digest (the only form
//! ever stored), the constant-time check of a presented key, and which role
//! each kind of request needs. The store keeps the digests
//! (`storage::keys`); the HTTP layer asks here whether a request may pass.

mod key;
mod role;

pub use key::{ApiKey, KeyError, PresentedKey, digest};
pub use role::Role;
