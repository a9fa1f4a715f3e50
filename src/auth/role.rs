//! Roles and the role each method needs. Roles are ordered: an admin key
//! may do everything a write key may, and a write key everything a read key
//! may. Which endpoints need no key at all is the route table's business
//! (`http::routes`).

use std::fmt;
use std::str::FromStr;

use axum::http::Method;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Role {
    /// GET: runs, histories, forecasts, jobs, the fleet, metrics.
    Read,
    /// Uploads, cancel and reanalyze (every POST).
    Write,
    /// Deletes.
    Admin,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Read => "read",
            Role::Write => "write",
            Role::Admin => "admin",
        }
    }

    /// True when a key of this role may make a request needing `needed`.
    pub fn allows(self, needed: Role) -> bool {
        self >= needed
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Role {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "read" => Ok(Role::Read),
            "write" => Ok(Role::Write),
            "admin" => Ok(Role::Admin),
            other => Err(format!(
                "unknown role {other:?}: expected read, write or admin"
            )),
        }
    }
}

impl Role {
    /// The role a request with `method` needs on any endpoint that takes
    /// a key: reads need read, deletes admin, and every other method
    /// (uploads, cancel, reanalyze, and methods no route takes) write.
    pub fn needed_for(method: &Method) -> Role {
        match *method {
            Method::GET | Method::HEAD | Method::OPTIONS => Role::Read,
            Method::DELETE => Role::Admin,
            _ => Role::Write,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_nest() {
        assert!(Role::Admin.allows(Role::Write));
        assert!(Role::Write.allows(Role::Read));
        assert!(!Role::Read.allows(Role::Write));
        assert!(!Role::Write.allows(Role::Admin));
    }

    #[test]
    fn methods_map_to_roles() {
        assert_eq!(Role::needed_for(&Method::GET), Role::Read);
        assert_eq!(Role::needed_for(&Method::POST), Role::Write);
        assert_eq!(Role::needed_for(&Method::DELETE), Role::Admin);
        // An unknown method still needs a key: it never slips through.
        assert_eq!(Role::needed_for(&Method::PATCH), Role::Write);
    }

    #[test]
    fn role_names_round_trip() {
        for r in [Role::Read, Role::Write, Role::Admin] {
            assert_eq!(r.as_str().parse::<Role>(), Ok(r));
        }
        assert!(
            "root"
                .parse::<Role>()
                .unwrap_err()
                .contains("read, write or admin")
        );
    }
}
