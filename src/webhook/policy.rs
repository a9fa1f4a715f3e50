//! Where a webhook may go. By default gyrocast refuses every target that
//! is not a public unicast address: loopback, private (RFC 1918, unique
//! local), shared (CGNAT), link-local, multicast, unspecified, "this
//! network" and broadcast addresses, in whatever spelling a URL gives
//! them (the WHATWG host parser of the `url` crate turns `2130706433`,
//! `0177.0.0.1`, `0x7f.1` and `127.1` into 127.0.0.1; IPv6 forms that
//! embed an IPv4 address are judged by that address), and the names
//! `localhost` and `*.localhost`. The operator's allow list
//! (`--webhook-allow`) lets chosen names, addresses, `host:port` pairs and
//! networks through.
//!
//! Pure: the upload handler asks [`WebhookPolicy::check_url`] about a
//! callback URL, the sender asks again before every attempt, and its DNS
//! resolver passes every resolved address through
//! [`WebhookPolicy::filter_resolved`], so a name cannot be re-pointed at a
//! refused address after the upload was accepted.

use std::fmt;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::str::FromStr;

use thiserror::Error;

/// A network in CIDR notation, stored with its host bits cleared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cidr {
    network: IpAddr,
    prefix: u8,
}

impl Cidr {
    /// `None` when `prefix` is longer than the address.
    pub fn new(addr: IpAddr, prefix: u8) -> Option<Self> {
        let network = match addr {
            IpAddr::V4(v4) if prefix <= 32 => {
                let mask = u32::MAX.checked_shl(32 - u32::from(prefix)).unwrap_or(0);
                IpAddr::V4(Ipv4Addr::from(u32::from(v4) & mask))
            }
            IpAddr::V6(v6) if prefix <= 128 => {
                let mask = u128::MAX.checked_shl(128 - u32::from(prefix)).unwrap_or(0);
                IpAddr::V6(Ipv6Addr::from(u128::from(v6) & mask))
            }
            _ => return None,
        };
        Some(Cidr { network, prefix })
    }

    pub fn contains(&self, ip: IpAddr) -> bool {
        Cidr::new(ip, self.prefix).is_some_and(|c| c.network == self.network)
    }
}

impl fmt::Display for Cidr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.network, self.prefix)
    }
}

/// One entry of the allow list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum AllowEntry {
    /// A host name (lower case, without a trailing dot), on every port or
    /// one. It is trusted whatever it resolves to.
    Name { name: String, port: Option<u16> },
    /// An address, on every port or one.
    Address { ip: IpAddr, port: Option<u16> },
    /// A network, every port.
    Network(Cidr),
}

impl fmt::Display for AllowEntry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AllowEntry::Name { name, port: None } => f.write_str(name),
            AllowEntry::Name {
                name,
                port: Some(p),
            } => write!(f, "{name}:{p}"),
            AllowEntry::Address { ip, port: None } => write!(f, "{ip}"),
            AllowEntry::Address {
                ip: IpAddr::V6(v6),
                port: Some(p),
            } => write!(f, "[{v6}]:{p}"),
            AllowEntry::Address {
                ip: IpAddr::V4(v4),
                port: Some(p),
            } => write!(f, "{v4}:{p}"),
            AllowEntry::Network(c) => write!(f, "{c}"),
        }
    }
}

/// Why an allow entry could not be read.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AllowEntryError {
    #[error("an entry is empty (two commas in a row?)")]
    Empty,
    #[error("{entry:?}: the prefix length must be a number from 0 to {max}")]
    Prefix { entry: String, max: u8 },
    #[error("{entry:?}: a network must start with an IP address, as in 10.0.0.0/8 or fd00::/8")]
    NetworkAddress { entry: String },
    #[error("{entry:?}: the port must be a number from 1 to 65535")]
    Port { entry: String },
    #[error("{entry:?}: not a host name, IP address, host:port or CIDR network ({reason})")]
    Host { entry: String, reason: String },
}

impl FromStr for AllowEntry {
    type Err = AllowEntryError;

    /// `lims.lab`, `lims.lab:8443`, `10.0.0.5`, `10.0.0.5:9000`, `fd00::5`,
    /// `[fd00::5]:9000`, `10.0.0.0/8` or `fd00::/8`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let entry = text.trim();
        if entry.is_empty() {
            return Err(AllowEntryError::Empty);
        }
        if let Some((addr, prefix)) = entry.split_once('/') {
            let addr = addr
                .strip_prefix('[')
                .and_then(|a| a.strip_suffix(']'))
                .unwrap_or(addr);
            let ip = IpAddr::from_str(addr).map_err(|_| AllowEntryError::NetworkAddress {
                entry: entry.to_string(),
            })?;
            let max = if ip.is_ipv4() { 32 } else { 128 };
            return prefix
                .parse::<u8>()
                .ok()
                .and_then(|p| Cidr::new(ip, p))
                .map(AllowEntry::Network)
                .ok_or_else(|| AllowEntryError::Prefix {
                    entry: entry.to_string(),
                    max,
                });
        }
        let port = |p: &str| {
            p.parse::<u16>()
                .ok()
                .filter(|p| *p != 0)
                .ok_or_else(|| AllowEntryError::Port {
                    entry: entry.to_string(),
                })
        };
        let (host, port) = if let Some(rest) = entry.strip_prefix('[') {
            let (v6, after) = rest.split_once(']').ok_or_else(|| AllowEntryError::Host {
                entry: entry.to_string(),
                reason: "an unclosed [".into(),
            })?;
            let port = match after {
                "" => None,
                p => Some(port(p.strip_prefix(':').ok_or_else(|| {
                    AllowEntryError::Port {
                        entry: entry.to_string(),
                    }
                })?)?),
            };
            (v6, port)
        } else if entry.matches(':').count() == 1 {
            let (host, p) = entry.split_once(':').unwrap_or((entry, ""));
            (host, Some(port(p)?))
        } else {
            (entry, None)
        };
        if let Ok(ip) = IpAddr::from_str(host) {
            return Ok(AllowEntry::Address { ip, port });
        }
        // The URL host parser, so that an entry is read the way a callback
        // URL's host is (`127.1` is 127.0.0.1 in both).
        match url::Host::parse(host) {
            Ok(url::Host::Ipv4(v4)) => Ok(AllowEntry::Address {
                ip: IpAddr::V4(v4),
                port,
            }),
            Ok(url::Host::Ipv6(v6)) => Ok(AllowEntry::Address {
                ip: IpAddr::V6(v6),
                port,
            }),
            Ok(url::Host::Domain(d)) => {
                let name = normal_name(&d);
                if name.is_empty()
                    || !name
                        .chars()
                        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '.' | '_'))
                {
                    return Err(AllowEntryError::Host {
                        entry: entry.to_string(),
                        reason: "a name has only letters, digits, '-', '_' and '.'".into(),
                    });
                }
                Ok(AllowEntry::Name { name, port })
            }
            Err(e) => Err(AllowEntryError::Host {
                entry: entry.to_string(),
                reason: e.to_string(),
            }),
        }
    }
}

/// Lower case, one trailing dot dropped: `LIMS.lab.` and `lims.lab` are
/// the same host.
fn normal_name(name: &str) -> String {
    name.strip_suffix('.').unwrap_or(name).to_ascii_lowercase()
}

/// The kinds of address refused by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AddressClass {
    Loopback,
    /// RFC 1918, IPv6 unique local (fc00::/7) and site-local (fec0::/10).
    Private,
    /// 100.64.0.0/10, carrier-grade NAT (RFC 6598).
    Shared,
    LinkLocal,
    Multicast,
    Unspecified,
    /// 0.0.0.0/8 other than 0.0.0.0.
    ThisNetwork,
    Broadcast,
}

impl AddressClass {
    /// With its article, to follow "is".
    pub fn describe(self) -> &'static str {
        match self {
            AddressClass::Loopback => "a loopback address",
            AddressClass::Private => "a private address",
            AddressClass::Shared => "a shared (carrier-grade NAT, 100.64.0.0/10) address",
            AddressClass::LinkLocal => "a link-local address",
            AddressClass::Multicast => "a multicast address",
            AddressClass::Unspecified => "the unspecified address",
            AddressClass::ThisNetwork => "a \"this network\" (0.0.0.0/8) address",
            AddressClass::Broadcast => "the broadcast address",
        }
    }
}

/// The IPv4 address inside an IPv6 one that stands for it: IPv4-mapped
/// (`::ffff:a.b.c.d`), IPv4-compatible (`::a.b.c.d`, but not `::` and
/// `::1`) and the NAT64 well-known prefix (`64:ff9b::a.b.c.d`).
pub fn embedded_ipv4(v6: Ipv6Addr) -> Option<Ipv4Addr> {
    if let Some(v4) = v6.to_ipv4_mapped() {
        return Some(v4);
    }
    let bits = u128::from(v6);
    let low = Ipv4Addr::from((bits & 0xffff_ffff) as u32);
    if bits >> 32 == 0 && bits > 1 {
        return Some(low);
    }
    if bits >> 32 == 0x0064_ff9b_0000_0000_0000_0000 {
        return Some(low);
    }
    None
}

fn classify_v4(v4: Ipv4Addr) -> Option<AddressClass> {
    let [a, b, ..] = v4.octets();
    if v4.is_unspecified() {
        Some(AddressClass::Unspecified)
    } else if a == 0 {
        Some(AddressClass::ThisNetwork)
    } else if v4.is_loopback() {
        Some(AddressClass::Loopback)
    } else if v4.is_private() {
        Some(AddressClass::Private)
    } else if a == 100 && (64..128).contains(&b) {
        Some(AddressClass::Shared)
    } else if v4.is_link_local() {
        Some(AddressClass::LinkLocal)
    } else if v4.is_multicast() {
        Some(AddressClass::Multicast)
    } else if v4.is_broadcast() {
        Some(AddressClass::Broadcast)
    } else {
        None
    }
}

/// What kind of refused address `ip` is, or `None` for a public one.
pub fn classify(ip: IpAddr) -> Option<AddressClass> {
    let v6 = match ip {
        IpAddr::V4(v4) => return classify_v4(v4),
        IpAddr::V6(v6) => v6,
    };
    if v6.is_unspecified() {
        return Some(AddressClass::Unspecified);
    }
    if v6.is_loopback() {
        return Some(AddressClass::Loopback);
    }
    if let Some(v4) = embedded_ipv4(v6) {
        return classify_v4(v4);
    }
    let first = v6.segments()[0];
    if v6.is_multicast() {
        Some(AddressClass::Multicast)
    } else if first & 0xfe00 == 0xfc00 || first & 0xffc0 == 0xfec0 {
        Some(AddressClass::Private)
    } else if first & 0xffc0 == 0xfe80 {
        Some(AddressClass::LinkLocal)
    } else {
        None
    }
}

/// Why a target was refused. The text names the rule and how to allow it.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum Refusal {
    #[error("{ip} is {}; allow it with --webhook-allow", .class.describe())]
    Address { ip: IpAddr, class: AddressClass },
    #[error("{ip} stands for {v4}, {}; allow it with --webhook-allow", .class.describe())]
    Embedded {
        ip: Ipv6Addr,
        v4: Ipv4Addr,
        class: AddressClass,
    },
    #[error("{name} is a loopback name; allow it with --webhook-allow")]
    LoopbackName { name: String },
    #[error("{name} resolves to {ip}, {}; allow it with --webhook-allow", .class.describe())]
    Resolved {
        name: String,
        ip: IpAddr,
        class: AddressClass,
    },
    #[error("the URL has no host")]
    NoHost,
}

/// How a target the policy lets through is to be reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// Every address the name resolves to must pass
    /// [`WebhookPolicy::filter_resolved`] at connect time.
    Checked,
    /// Allowed by the operator as it stands (a listed name, or an address
    /// literal already judged): no check at connect time.
    Trusted,
}

/// The allow list and the decisions made with it.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WebhookPolicy {
    allow: Vec<AllowEntry>,
}

impl WebhookPolicy {
    pub fn new(allow: Vec<AllowEntry>) -> Self {
        WebhookPolicy { allow }
    }

    pub fn allow_list(&self) -> &[AllowEntry] {
        &self.allow
    }

    /// True when the allow list lets `ip` through on `port` (`None`: at
    /// connect time, where the port is not known, so only entries without
    /// a port count). An IPv6 address that stands for an IPv4 one is
    /// allowed by entries for either.
    fn allows_ip(&self, ip: IpAddr, port: Option<u16>) -> bool {
        let embedded = match ip {
            IpAddr::V6(v6) => embedded_ipv4(v6).map(IpAddr::V4),
            IpAddr::V4(_) => None,
        };
        let same = |a: IpAddr| a == ip || Some(a) == embedded;
        self.allow.iter().any(|e| match e {
            AllowEntry::Address { ip: a, port: p } => same(*a) && (p.is_none() || *p == port),
            AllowEntry::Network(c) => c.contains(ip) || embedded.is_some_and(|v4| c.contains(v4)),
            AllowEntry::Name { .. } => false,
        })
    }

    /// The address rule alone: allowed, public, or refused.
    fn judge_ip(&self, ip: IpAddr, port: Option<u16>) -> Result<(), Refusal> {
        if self.allows_ip(ip, port) {
            return Ok(());
        }
        match (ip, classify(ip)) {
            (_, None) => Ok(()),
            (IpAddr::V6(v6), Some(class)) => Err(match embedded_ipv4(v6) {
                Some(v4) => Refusal::Embedded { ip: v6, v4, class },
                None => Refusal::Address { ip, class },
            }),
            (IpAddr::V4(_), Some(class)) => Err(Refusal::Address { ip, class }),
        }
    }

    /// Decides for a URL's host and port, before any DNS: an address
    /// literal is judged here for good; a name is refused only when it is
    /// `localhost` or under `.localhost`, else it is judged by what it
    /// resolves to ([`Route::Checked`]) unless the allow list names it.
    pub fn check_host(&self, host: &url::Host<&str>, port: u16) -> Result<Route, Refusal> {
        let name = match host {
            url::Host::Ipv4(v4) => {
                return self
                    .judge_ip(IpAddr::V4(*v4), Some(port))
                    .map(|()| Route::Trusted);
            }
            url::Host::Ipv6(v6) => {
                return self
                    .judge_ip(IpAddr::V6(*v6), Some(port))
                    .map(|()| Route::Trusted);
            }
            url::Host::Domain(d) => normal_name(d),
        };
        let listed = self.allow.iter().any(|e| {
            matches!(e, AllowEntry::Name { name: n, port: p }
                if *n == name && (p.is_none() || *p == Some(port)))
        });
        if listed {
            Ok(Route::Trusted)
        } else if name == "localhost" || name.ends_with(".localhost") {
            Err(Refusal::LoopbackName { name })
        } else {
            Ok(Route::Checked)
        }
    }

    /// [`check_host`](Self::check_host) for a whole URL.
    pub fn check_url(&self, url: &url::Url) -> Result<Route, Refusal> {
        let host = url.host().ok_or(Refusal::NoHost)?;
        let port = url.port_or_known_default().unwrap_or(80);
        self.check_host(&host, port)
    }

    /// The addresses `name` resolved to that may be connected to, in
    /// their order. When every one is refused, the refusal of the first;
    /// no addresses at all give an empty list.
    pub fn filter_resolved(
        &self,
        name: &str,
        addrs: impl IntoIterator<Item = SocketAddr>,
    ) -> Result<Vec<SocketAddr>, Refusal> {
        let mut first_refusal = None;
        let mut kept = Vec::new();
        for addr in addrs {
            match self.judge_ip(addr.ip(), None) {
                Ok(()) => kept.push(addr),
                Err(_) if first_refusal.is_some() => {}
                Err(_) => first_refusal = classify(addr.ip()).map(|class| (addr.ip(), class)),
            }
        }
        match first_refusal {
            Some((ip, class)) if kept.is_empty() => Err(Refusal::Resolved {
                name: normal_name(name),
                ip,
                class,
            }),
            _ => Ok(kept),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn policy(entries: &[&str]) -> WebhookPolicy {
        WebhookPolicy::new(entries.iter().map(|e| e.parse().unwrap()).collect())
    }

    fn check(p: &WebhookPolicy, url: &str) -> Result<Route, Refusal> {
        p.check_url(&url::Url::parse(url).unwrap())
    }

    fn refused_as(url: &str) -> String {
        match check(&WebhookPolicy::default(), url) {
            Err(r) => r.to_string(),
            Ok(route) => panic!("{url} let through ({route:?})"),
        }
    }

    #[test]
    fn every_spelling_of_loopback_is_refused() {
        for url in [
            "http://127.0.0.1:8080/admin/shutdown?confirm=yes",
            "http://127.0.0.1./",
            "http://2130706433/",
            "http://0177.0.0.1/",
            "http://0x7f.0.0.1/",
            "http://0x7f000001/",
            "http://017700000001/",
            "http://127.1/",
            "http://127.0.1/",
            "http://%31%32%37.0.0.1/",
            "http://\u{ff11}\u{ff12}\u{ff17}.0.0.1/",
            "http://127.255.255.254/",
            "https://127.0.0.1/",
        ] {
            let why = refused_as(url);
            assert!(why.contains("loopback"), "{url}: {why}");
            assert!(why.contains("--webhook-allow"), "{url}: {why}");
        }
        assert_eq!(
            refused_as("http://2130706433:9/"),
            "127.0.0.1 is a loopback address; allow it with --webhook-allow"
        );
    }

    #[test]
    fn ipv6_forms_are_judged_by_the_ipv4_they_stand_for() {
        for (url, class) in [
            ("http://[::1]/", "loopback"),
            ("http://[0:0:0:0:0:0:0:1]/", "loopback"),
            ("http://[::ffff:127.0.0.1]/", "127.0.0.1, a loopback"),
            ("http://[::ffff:7f00:1]/", "127.0.0.1, a loopback"),
            ("http://[::127.0.0.1]/", "127.0.0.1, a loopback"),
            ("http://[64:ff9b::127.0.0.1]/", "127.0.0.1, a loopback"),
            ("http://[::ffff:10.0.0.5]/", "10.0.0.5, a private"),
            ("http://[::ffff:169.254.169.254]/", "link-local"),
            ("http://[::]/", "unspecified"),
            ("http://[fd00::1]/", "private"),
            ("http://[fc00::1]/", "private"),
            ("http://[fec0::1]/", "private"),
            ("http://[fe80::1]/", "link-local"),
            ("http://[febf::1]/", "link-local"),
            ("http://[ff02::1]/", "multicast"),
        ] {
            let why = refused_as(url);
            assert!(why.contains(class), "{url}: {why}");
        }
        assert_eq!(
            check(&WebhookPolicy::default(), "http://[2001:db8::1]/"),
            Ok(Route::Trusted)
        );
        assert_eq!(
            check(&WebhookPolicy::default(), "http://[::ffff:8.8.8.8]/"),
            Ok(Route::Trusted)
        );
    }

    #[test]
    fn the_other_refused_ranges() {
        for (url, class) in [
            ("http://10.0.0.5/", "private"),
            ("http://172.16.0.1/", "private"),
            ("http://172.31.255.255/", "private"),
            ("http://192.168.1.1/", "private"),
            ("http://169.254.169.254/latest/meta-data/", "link-local"),
            ("http://100.64.0.1/", "carrier-grade NAT"),
            ("http://100.127.255.255/", "carrier-grade NAT"),
            ("http://224.0.0.1/", "multicast"),
            ("http://239.255.255.250/", "multicast"),
            ("http://0.0.0.0/", "unspecified"),
            ("http://0/", "unspecified"),
            ("http://0.1.2.3/", "this network"),
            ("http://255.255.255.255/", "broadcast"),
            ("http://4294967295/", "broadcast"),
        ] {
            let why = refused_as(url);
            assert!(why.contains(class), "{url}: {why}");
        }
        for public in [
            "http://8.8.8.8/",
            "http://100.63.255.255/",
            "http://100.128.0.0/",
            "http://172.32.0.1/",
            "http://11.0.0.1/",
            "http://1.1.1.1/",
        ] {
            assert_eq!(
                check(&WebhookPolicy::default(), public),
                Ok(Route::Trusted),
                "{public}"
            );
        }
    }

    #[test]
    fn localhost_names_are_refused_other_names_checked_at_connect() {
        for url in [
            "http://localhost/",
            "http://LOCALHOST:8080/",
            "http://localhost./",
            "http://api.localhost/",
            "http://a.b.LocalHost./",
        ] {
            assert!(refused_as(url).contains("loopback name"), "{url}");
        }
        for url in [
            "http://lims.lab/",
            "http://notlocalhost/",
            "http://localhost.lab/",
        ] {
            assert_eq!(
                check(&WebhookPolicy::default(), url),
                Ok(Route::Checked),
                "{url}"
            );
        }
    }

    #[test]
    fn allow_entries_parse() {
        let parsed = |s: &str| s.parse::<AllowEntry>().unwrap();
        assert_eq!(
            parsed("LIMS.lab."),
            AllowEntry::Name {
                name: "lims.lab".into(),
                port: None
            }
        );
        assert_eq!(
            parsed(" lims.lab:8443 "),
            AllowEntry::Name {
                name: "lims.lab".into(),
                port: Some(8443)
            }
        );
        assert_eq!(
            parsed("10.0.0.5"),
            AllowEntry::Address {
                ip: "10.0.0.5".parse().unwrap(),
                port: None
            }
        );
        assert_eq!(parsed("127.1"), parsed("127.0.0.1"));
        assert_eq!(
            parsed("127.0.0.1:9000"),
            AllowEntry::Address {
                ip: "127.0.0.1".parse().unwrap(),
                port: Some(9000)
            }
        );
        assert_eq!(
            parsed("fd00::5"),
            AllowEntry::Address {
                ip: "fd00::5".parse().unwrap(),
                port: None
            }
        );
        assert_eq!(
            parsed("[fd00::5]:9000"),
            AllowEntry::Address {
                ip: "fd00::5".parse().unwrap(),
                port: Some(9000)
            }
        );
        assert_eq!(parsed("[::1]"), parsed("::1"));
        assert_eq!(parsed("10.1.2.3/8").to_string(), "10.0.0.0/8");
        assert_eq!(parsed("fd12:3456::1/16").to_string(), "fd12::/16");
        assert_eq!(parsed("[fd00::]/8").to_string(), "fd00::/8");
        assert_eq!(parsed("0.0.0.0/0").to_string(), "0.0.0.0/0");
        for text in ["lims.lab:8443", "10.0.0.5:9000", "[fd00::5]:9000", "lims"] {
            assert_eq!(parsed(text).to_string(), text);
        }
    }

    #[test]
    fn bad_allow_entries_name_themselves() {
        let err = |s: &str| s.parse::<AllowEntry>().unwrap_err();
        assert_eq!(err(""), AllowEntryError::Empty);
        assert_eq!(err("  "), AllowEntryError::Empty);
        assert!(matches!(
            err("10.0.0.0/33"),
            AllowEntryError::Prefix { max: 32, .. }
        ));
        assert!(matches!(
            err("fd00::/129"),
            AllowEntryError::Prefix { max: 128, .. }
        ));
        assert!(matches!(err("10.0.0.0/x"), AllowEntryError::Prefix { .. }));
        assert!(matches!(
            err("lims/8"),
            AllowEntryError::NetworkAddress { .. }
        ));
        assert!(matches!(err("lims:0"), AllowEntryError::Port { .. }));
        assert!(matches!(err("lims:99999"), AllowEntryError::Port { .. }));
        assert!(matches!(err("lims:"), AllowEntryError::Port { .. }));
        assert!(matches!(err("[fd00::5]9000"), AllowEntryError::Port { .. }));
        assert!(matches!(err("[fd00::5"), AllowEntryError::Host { .. }));
        assert!(matches!(err("li ms"), AllowEntryError::Host { .. }));
        assert!(matches!(err("*.lab"), AllowEntryError::Host { .. }));
        let text = err("10.0.0.0/33").to_string();
        assert!(
            text.contains("10.0.0.0/33") && text.contains("0 to 32"),
            "{text}"
        );
    }

    #[test]
    fn the_allow_list_lets_chosen_targets_through() {
        let p = policy(&[
            "10.0.0.5",
            "127.0.0.1:9000",
            "fd00::/8",
            "lims.lab",
            "localhost:8080",
        ]);
        assert_eq!(check(&p, "http://10.0.0.5:1234/"), Ok(Route::Trusted));
        assert_eq!(check(&p, "http://[::ffff:10.0.0.5]/"), Ok(Route::Trusted));
        assert!(check(&p, "http://10.0.0.6/").is_err());
        assert_eq!(check(&p, "http://127.0.0.1:9000/hook"), Ok(Route::Trusted));
        assert_eq!(check(&p, "http://2130706433:9000/hook"), Ok(Route::Trusted));
        assert!(check(&p, "http://127.0.0.1:9001/hook").is_err());
        assert!(check(&p, "http://127.0.0.1/hook").is_err());
        assert_eq!(check(&p, "http://[fd12::1]/"), Ok(Route::Trusted));
        assert_eq!(check(&p, "http://LIMS.lab./"), Ok(Route::Trusted));
        assert_eq!(check(&p, "https://lims.lab/"), Ok(Route::Trusted));
        assert_eq!(check(&p, "http://localhost:8080/"), Ok(Route::Trusted));
        assert!(check(&p, "http://localhost:8081/").is_err());
        assert_eq!(check(&p, "http://other.lab/"), Ok(Route::Checked));
        let v4net = policy(&["127.0.0.0/8"]);
        assert_eq!(check(&v4net, "http://127.0.0.2/"), Ok(Route::Trusted));
        assert_eq!(
            check(&v4net, "http://[::ffff:127.0.0.2]/"),
            Ok(Route::Trusted)
        );
        assert!(check(&v4net, "http://[::1]/").is_err());
    }

    #[test]
    fn resolved_addresses_are_filtered() {
        let sock = |s: &str| s.parse::<SocketAddr>().unwrap();
        let open = WebhookPolicy::default();
        let refused = open
            .filter_resolved("Rebind.Example.", [sock("127.0.0.1:0"), sock("[::1]:0")])
            .unwrap_err();
        assert_eq!(
            refused.to_string(),
            "rebind.example resolves to 127.0.0.1, a loopback address; allow it with --webhook-allow"
        );
        assert!(matches!(
            open.filter_resolved("meta.example", [sock("[::ffff:169.254.169.254]:0")]),
            Err(Refusal::Resolved {
                class: AddressClass::LinkLocal,
                ..
            })
        ));
        // Mixed answers: only the public addresses are kept.
        assert_eq!(
            open.filter_resolved(
                "mixed.example",
                [sock("10.0.0.1:0"), sock("93.184.215.14:0"), sock("[::1]:0")]
            ),
            Ok(vec![sock("93.184.215.14:0")])
        );
        assert_eq!(open.filter_resolved("none.example", []), Ok(vec![]));
        // At connect time the port is unknown: an entry with a port does
        // not open the address, one without does.
        let with_port = policy(&["127.0.0.1:9000"]);
        assert!(
            with_port
                .filter_resolved("x.example", [sock("127.0.0.1:0")])
                .is_err()
        );
        let lan = policy(&["10.0.0.0/8", "127.0.0.1"]);
        assert_eq!(
            lan.filter_resolved("lims.example", [sock("10.2.3.4:0"), sock("127.0.0.1:0")]),
            Ok(vec![sock("10.2.3.4:0"), sock("127.0.0.1:0")])
        );
    }

    #[test]
    fn embedded_ipv4_only_where_it_stands_for_one() {
        let v6 = |s: &str| s.parse::<Ipv6Addr>().unwrap();
        assert_eq!(embedded_ipv4(v6("::1")), None);
        assert_eq!(embedded_ipv4(v6("::")), None);
        assert_eq!(embedded_ipv4(v6("::2")), Some(Ipv4Addr::new(0, 0, 0, 2)));
        assert_eq!(
            embedded_ipv4(v6("::ffff:1.2.3.4")),
            Some(Ipv4Addr::new(1, 2, 3, 4))
        );
        assert_eq!(embedded_ipv4(v6("2001:db8::1.2.3.4")), None);
        assert_eq!(
            classify(IpAddr::V6(v6("::2"))),
            Some(AddressClass::ThisNetwork)
        );
    }
}
