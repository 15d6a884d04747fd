//! `rsmc serve`: 127.0.0.1 only, GET/HEAD of its own files, bounded requests, Ctrl-C. A binary
//! built before the page (web/build.sh) says how to build it instead; both are checked.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn get(addr: &str, raw: &[u8]) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let _ = s.write_all(raw);
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    String::from_utf8_lossy(&out).to_string()
}

#[test]
fn serve_answers_only_what_it_should_and_stops_on_ctrl_c() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rsmc"))
        .args(["serve", "--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut line = Vec::new();
    let mut byte = [0u8; 1];
    while stdout.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
        line.push(byte[0]);
    }
    let line = String::from_utf8_lossy(&line).to_string();
    if line.is_empty() {
        // built without the page: the error says how to get it
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("web/build.sh"), "{err}");
        return;
    }
    let addr = line
        .split("http://")
        .nth(1)
        .and_then(|s| s.split('/').next())
        .unwrap()
        .to_string();
    assert!(addr.starts_with("127.0.0.1:"), "{line}");
    let r = get(&addr, b"GET / HTTP/1.1\r\nHost: x\r\n\r\n");
    assert!(
        r.starts_with("HTTP/1.1 200 OK") && r.contains("text/html"),
        "{r}"
    );
    let r = get(&addr, b"GET /rsmc_wasm.wasm HTTP/1.1\r\n\r\n");
    assert!(r.contains("application/wasm"), "{}", &r[..200.min(r.len())]);
    assert!(get(&addr, b"POST / HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 405"));
    assert!(get(&addr, b"GET /../Cargo.toml HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 404"));
    assert!(get(&addr, b"GET /scenario.toml HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 404"));
    let mut huge = b"GET / HTTP/1.1\r\nX: ".to_vec();
    huge.extend(std::iter::repeat_n(b'a', 10_000));
    assert!(get(&addr, &huge).starts_with("HTTP/1.1 431"));
    // a client that never finishes its request does not hold the server
    let _slow = TcpStream::connect(&addr).unwrap();
    let t = Instant::now();
    assert!(get(&addr, b"GET / HTTP/1.1\r\n\r\n").starts_with("HTTP/1.1 200"));
    assert!(t.elapsed() < Duration::from_secs(4));
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let t = Instant::now();
    let status = child.wait().unwrap();
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
    assert!(status.success());
}
