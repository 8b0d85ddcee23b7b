//! Who may talk to the server. Bound to a loopback address, it answers only requests that name
//! it by a loopback host (a web page elsewhere cannot reach it through DNS rebinding); bound to
//! any other address it also requires the token printed at start, on every request, as a
//! `token` query parameter or the cookie the page gets with it. A WebSocket must come from the
//! server's own page (its `Origin` is the server), so another site open in the same browser
//! cannot drive it.

use axum::http::{HeaderMap, header};

/// The cookie that carries the token after the first request.
pub const COOKIE: &str = "volray_token";

/// The access rules of one server.
#[derive(Clone, Debug)]
pub struct Access {
    /// The token every request must carry, when the server is reachable from other machines.
    pub token: Option<String>,
    /// True when bound to a loopback address.
    pub loopback: bool,
}

/// Why a request is refused.
#[derive(Debug, PartialEq, Eq)]
pub enum Refusal {
    /// The `Host` header is not a loopback name on a loopback server.
    Host,
    /// The token is missing or wrong.
    Token,
    /// A WebSocket from another site.
    Origin,
}

impl Refusal {
    /// The message sent with the 403.
    pub fn message(&self) -> &'static str {
        match self {
            Refusal::Host => "forbidden: this server answers only to localhost",
            Refusal::Token => {
                "forbidden: open the address with the token that `volray serve` printed"
            }
            Refusal::Origin => "forbidden: a WebSocket from another site",
        }
    }
}

impl Access {
    /// A random token of 128 bits, as 32 hex digits.
    pub fn new_token() -> std::io::Result<String> {
        let mut bytes = [0u8; 16];
        getrandom::fill(&mut bytes).map_err(|e| std::io::Error::other(e.to_string()))?;
        Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
    }

    /// Checks a request's headers and query; `websocket` for the upgrade request.
    pub fn check(
        &self,
        headers: &HeaderMap,
        query: Option<&str>,
        websocket: bool,
    ) -> Result<(), Refusal> {
        let host = headers
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .unwrap_or("");
        if self.loopback && !is_loopback_host(host) {
            return Err(Refusal::Host);
        }
        if let Some(token) = &self.token
            && !(query_token(query).is_some_and(|t| same(t, token))
                || cookie_token(headers).is_some_and(|t| same(t, token)))
        {
            return Err(Refusal::Token);
        }
        if websocket && let Some(origin) = headers.get(header::ORIGIN) {
            let origin = origin.to_str().unwrap_or("");
            let own = ["http://", "https://"]
                .iter()
                .any(|scheme| origin.strip_prefix(scheme) == Some(host));
            if !own {
                return Err(Refusal::Origin);
            }
        }
        Ok(())
    }
}

/// `localhost`, `127.x.y.z` or `[::1]`, with or without a port.
fn is_loopback_host(host: &str) -> bool {
    let name = if let Some(rest) = host.strip_prefix('[') {
        rest.split(']').next().unwrap_or("")
    } else {
        host.rsplit_once(':').map_or(host, |(name, _)| name)
    };
    name.eq_ignore_ascii_case("localhost")
        || name == "::1"
        || name
            .parse::<std::net::Ipv4Addr>()
            .is_ok_and(|ip| ip.is_loopback())
}

fn query_token(query: Option<&str>) -> Option<&str> {
    query?
        .split('&')
        .find_map(|pair| pair.strip_prefix("token="))
}

fn cookie_token(headers: &HeaderMap) -> Option<&str> {
    headers
        .get_all(header::COOKIE)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(';'))
        .find_map(|c| c.trim().strip_prefix(COOKIE)?.strip_prefix('='))
}

/// Compares in time independent of where the strings differ.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn headers(pairs: &[(header::HeaderName, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.append(k.clone(), HeaderValue::from_str(v).unwrap());
        }
        h
    }

    #[test]
    fn a_loopback_server_answers_only_loopback_names() {
        let access = Access {
            token: None,
            loopback: true,
        };
        for host in [
            "localhost:8000",
            "127.0.0.1:8000",
            "[::1]:8000",
            "LOCALHOST",
        ] {
            assert_eq!(
                access.check(&headers(&[(header::HOST, host)]), None, false),
                Ok(()),
                "{host}"
            );
        }
        for host in ["evil.example:8000", "10.0.0.1:8000", ""] {
            assert_eq!(
                access.check(&headers(&[(header::HOST, host)]), None, false),
                Err(Refusal::Host),
                "{host}"
            );
        }
    }

    #[test]
    fn the_token_comes_in_the_query_or_the_cookie() {
        let access = Access {
            token: Some("abc123".into()),
            loopback: false,
        };
        let host = (header::HOST, "box:8000");
        assert_eq!(
            access.check(&headers(std::slice::from_ref(&host)), None, false),
            Err(Refusal::Token)
        );
        assert_eq!(
            access.check(
                &headers(std::slice::from_ref(&host)),
                Some("token=abc124"),
                false
            ),
            Err(Refusal::Token)
        );
        assert_eq!(
            access.check(
                &headers(std::slice::from_ref(&host)),
                Some("x=1&token=abc123"),
                false
            ),
            Ok(())
        );
        let cookie = (header::COOKIE, "a=b; volray_token=abc123");
        assert_eq!(
            access.check(&headers(&[host.clone(), cookie]), None, false),
            Ok(())
        );
        let wrong = (header::COOKIE, "volray_token=abc12");
        assert_eq!(
            access.check(&headers(&[host, wrong]), None, false),
            Err(Refusal::Token)
        );
    }

    #[test]
    fn a_websocket_must_come_from_the_servers_page() {
        let access = Access {
            token: None,
            loopback: true,
        };
        let host = (header::HOST, "127.0.0.1:8000");
        let own = (header::ORIGIN, "http://127.0.0.1:8000");
        assert_eq!(
            access.check(&headers(&[host.clone(), own]), None, true),
            Ok(())
        );
        let other = (header::ORIGIN, "http://evil.example");
        assert_eq!(
            access.check(&headers(&[host, other]), None, true),
            Err(Refusal::Origin)
        );
    }

    #[test]
    fn tokens_are_random_hex() {
        let (a, b) = (Access::new_token().unwrap(), Access::new_token().unwrap());
        assert_eq!(a.len(), 32);
        assert!(a.bytes().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }
}
