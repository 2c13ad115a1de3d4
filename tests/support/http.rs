//! A loopback HTTP/1.1 server (std `TcpListener` on 127.0.0.1, one thread per connection)
//! over a folder, for `fetch` tests: `GET` with `Range: bytes=N-` (206), and faults
//! injected per path: a flipped byte, a truncated file, a connection cut halfway, a 404,
//! a stall. Every request is logged (path, range start, body bytes sent).

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What the server does wrong for a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// One byte in the middle of the body flipped.
    FlipByte,
    /// Only the first half of the file, announced as the whole (a short file).
    Truncate,
    /// The whole length announced, the connection closed after half of it.
    Cut,
    /// 404 Not Found.
    NotFound,
    /// Headers and a few bytes, then nothing for a minute.
    Stall,
}

/// One request served.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Request {
    /// The path requested, without the leading `/`.
    pub path: String,
    /// `Range: bytes=N-`, if given.
    pub range_from: Option<u64>,
    /// Body bytes written.
    pub sent: u64,
}

#[derive(Default)]
struct State {
    faults: BTreeMap<String, Fault>,
    log: Vec<Request>,
}

/// A running server; it serves until the test process ends.
#[derive(Clone)]
pub struct Server {
    /// `http://127.0.0.1:PORT/`.
    pub url: String,
    state: Arc<Mutex<State>>,
}

impl Server {
    /// Serves `root` on a free loopback port.
    pub fn start(root: &Path) -> Server {
        let listener = TcpListener::bind("127.0.0.1:0").expect("a loopback port");
        let url = format!("http://{}/", listener.local_addr().unwrap());
        let state = Arc::new(Mutex::new(State::default()));
        let (root, st) = (root.to_path_buf(), state.clone());
        std::thread::spawn(move || {
            for stream in listener.incoming().flatten() {
                let (root, st) = (root.clone(), st.clone());
                std::thread::spawn(move || {
                    let _ = serve(stream, &root, &st);
                });
            }
        });
        Server { url, state }
    }

    /// Injects `fault` for every request of `path` (relative to the root) until cleared.
    pub fn fault(&self, path: &str, fault: Fault) {
        self.state.lock().unwrap().faults.insert(path.into(), fault);
    }

    /// Removes every fault.
    pub fn clear_faults(&self) {
        self.state.lock().unwrap().faults.clear();
    }

    /// The requests served so far.
    pub fn requests(&self) -> Vec<Request> {
        self.state.lock().unwrap().log.clone()
    }

    /// Body bytes sent so far.
    pub fn bytes_sent(&self) -> u64 {
        self.requests().iter().map(|r| r.sent).sum()
    }
}

fn serve(stream: TcpStream, root: &Path, state: &Mutex<State>) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut line = String::new();
    reader.read_line(&mut line)?;
    let path = line
        .split_whitespace()
        .nth(1)
        .unwrap_or("/")
        .trim_start_matches('/')
        .to_string();
    let mut range_from = None;
    loop {
        let mut h = String::new();
        if reader.read_line(&mut h)? == 0 || h.trim().is_empty() {
            break;
        }
        let lower = h.to_ascii_lowercase();
        if let Some(v) = lower.strip_prefix("range: bytes=") {
            range_from = v.trim().trim_end_matches('-').parse().ok();
        }
    }
    let fault = state.lock().unwrap().faults.get(&path).copied();
    let sent = respond(stream, &root.join(&path), range_from, fault)?;
    state.lock().unwrap().log.push(Request {
        path,
        range_from,
        sent,
    });
    Ok(())
}

fn respond(
    mut s: TcpStream,
    file: &PathBuf,
    range_from: Option<u64>,
    fault: Option<Fault>,
) -> std::io::Result<u64> {
    let body = match std::fs::read(file) {
        Ok(b) if fault != Some(Fault::NotFound) => b,
        _ => {
            s.write_all(
                b"HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
            )?;
            return Ok(0);
        }
    };
    let mut body = body;
    match fault {
        Some(Fault::FlipByte) => {
            let mid = body.len() / 2;
            body[mid] ^= 0x01;
        }
        Some(Fault::Truncate) => body.truncate(body.len() / 2),
        _ => {}
    }
    let total = body.len() as u64;
    let from = range_from.filter(|&n| n > 0 && n < total).unwrap_or(0);
    let status = if from > 0 {
        format!(
            "206 Partial Content\r\nContent-Range: bytes {from}-{}/{total}",
            total - 1
        )
    } else {
        "200 OK".to_string()
    };
    let part = &body[from as usize..];
    write!(
        s,
        "HTTP/1.1 {status}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        part.len()
    )?;
    let send = match fault {
        Some(Fault::Cut) => part.len() / 2,
        Some(Fault::Stall) => part.len().min(100),
        _ => part.len(),
    };
    s.write_all(&part[..send])?;
    s.flush()?;
    if fault == Some(Fault::Stall) {
        std::thread::sleep(Duration::from_secs(60));
    }
    Ok(send as u64)
}
