//! `rsmc serve [SCENARIO] [--port N]`: the tuning page from the binary, on 127.0.0.1 only.
//!
//! A small HTTP/1.1 server over `std::net`: GET and HEAD of the embedded files (and of
//! `/scenario.toml`, the scenario given on the command line), requests bounded to 8 KiB of head
//! and 2 s per request, one connection at a time, `Connection: close`. Ctrl-C and SIGTERM stop it
//! within a tenth of a second.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::time::Duration;

use rsmc_sim::Error;

include!(concat!(env!("OUT_DIR"), "/site.rs"));

/// Bytes of request head accepted.
pub const MAX_HEAD: usize = 8192;

/// Whether the page was built into this binary.
pub fn has_site() -> bool {
    SITE.iter().any(|(n, _, _)| *n == "index.html")
}

fn respond(s: &mut TcpStream, code: &str, ty: &str, body: &[u8], head_only: bool) {
    let head = format!(
        "HTTP/1.1 {code}\r\nContent-Type: {ty}\r\nContent-Length: {}\r\nCache-Control: no-store\r\n\
         X-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = s.write_all(head.as_bytes());
    if !head_only {
        let _ = s.write_all(body);
    }
}

fn handle(mut s: TcpStream, scenario: Option<&str>) {
    // short reads against a deadline: a slow client cannot hold the server, and Ctrl-C is seen
    let _ = s.set_read_timeout(Some(Duration::from_millis(200)));
    let _ = s.set_write_timeout(Some(Duration::from_secs(2)));
    let deadline = std::time::Instant::now() + Duration::from_secs(2);
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    while !buf.windows(4).any(|w| w == b"\r\n\r\n") {
        if crate::interrupt::stopped() || std::time::Instant::now() > deadline {
            return;
        }
        if buf.len() > MAX_HEAD {
            return respond(
                &mut s,
                "431 Request Header Fields Too Large",
                "text/plain",
                b"request head too large\n",
                false,
            );
        }
        match s.read(&mut chunk) {
            Ok(0) => return,
            Ok(n) => buf.extend_from_slice(&chunk[..n]),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(_) => return,
        }
    }
    let head = String::from_utf8_lossy(&buf);
    let mut parts = head.lines().next().unwrap_or("").split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let head_only = method == "HEAD";
    if method != "GET" && !head_only {
        return respond(
            &mut s,
            "405 Method Not Allowed",
            "text/plain",
            b"GET or HEAD only\n",
            false,
        );
    }
    let path = target.split(['?', '#']).next().unwrap_or("/");
    let name = match path.trim_start_matches('/') {
        "" => "index.html",
        n => n,
    };
    if name == "scenario.toml" {
        return match scenario {
            Some(t) => respond(
                &mut s,
                "200 OK",
                "text/plain; charset=utf-8",
                t.as_bytes(),
                head_only,
            ),
            None => respond(
                &mut s,
                "404 Not Found",
                "text/plain",
                b"no scenario given\n",
                head_only,
            ),
        };
    }
    match SITE.iter().find(|(n, _, _)| *n == name) {
        Some((_, ty, body)) => respond(&mut s, "200 OK", ty, body, head_only),
        None => respond(
            &mut s,
            "404 Not Found",
            "text/plain",
            b"not found\n",
            head_only,
        ),
    }
}

/// Serves until Ctrl-C; `ready` is called with the address once the socket listens.
pub fn serve(scenario: Option<&Path>, port: u16, ready: impl FnOnce(&str)) -> Result<(), Error> {
    if !has_site() {
        return Err(Error::Scenario(rsmc_sim::ScenarioError::at_path(
            "serve",
            "this binary was built without the page: run `bash web/build.sh`, then rebuild \
             (`cargo build --release -p rsmc-cli`)",
        )));
    }
    // the scenario is checked now, so a bad file fails here and not in the page
    let text = match scenario {
        Some(p) => {
            let sc = rsmc_sim::Scenario::from_file(p)?;
            Some(sc.to_toml())
        }
        None => None,
    };
    let listener = TcpListener::bind(("127.0.0.1", port)).map_err(|e| Error::io("127.0.0.1", e))?;
    listener
        .set_nonblocking(true)
        .map_err(|e| Error::io("127.0.0.1", e))?;
    let addr = listener
        .local_addr()
        .map_err(|e| Error::io("127.0.0.1", e))?;
    ready(&format!("http://{addr}/"));
    while !crate::interrupt::stopped() {
        match listener.accept() {
            Ok((s, _)) => {
                let _ = s.set_nonblocking(false);
                handle(s, text.as_deref());
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(20))
            }
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    Err(Error::Interrupted)
}
