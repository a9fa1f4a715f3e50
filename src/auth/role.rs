//! Roles and the role each request needs. Roles are ordered: an admin key
//! may do everything a write key may, and a write key everything a read key
//! may.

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

/// The role a request needs, or `None` for the open endpoints (liveness,
/// readiness, the API description and the dashboard's static files, which
/// hold no data).
pub fn required_role(method: &Method, path: &str) -> Option<Role> {
    if matches!(
        path,
        "/healthz" | "/readyz" | "/openapi.yaml" | "/" | "/dashboard/app.js" | "/dashboard/app.css"
    ) {
        return None;
    }
    Some(match *method {
        Method::GET | Method::HEAD | Method::OPTIONS => Role::Read,
        Method::DELETE => Role::Admin,
        _ => Role::Write,
    })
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
    fn requests_map_to_roles() {
        assert_eq!(required_role(&Method::GET, "/v1/fleet"), Some(Role::Read));
        assert_eq!(
            required_role(&Method::POST, "/v1/gyros/A/runs"),
            Some(Role::Write)
        );
        assert_eq!(
            required_role(&Method::DELETE, "/v1/runs/1"),
            Some(Role::Admin)
        );
        assert_eq!(required_role(&Method::GET, "/healthz"), None);
        assert_eq!(required_role(&Method::GET, "/readyz"), None);
        assert_eq!(required_role(&Method::GET, "/"), None);
        assert_eq!(required_role(&Method::GET, "/dashboard/app.js"), None);
        assert_eq!(
            required_role(&Method::GET, "/dashboard/../v1/fleet"),
            Some(Role::Read)
        );
        // An unknown method still needs a key: it never slips through.
        assert_eq!(
            required_role(&Method::PATCH, "/v1/runs/1"),
            Some(Role::Write)
        );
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
