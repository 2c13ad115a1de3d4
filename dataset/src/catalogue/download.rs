//! Getting one file's bytes into its `.part` file: over HTTP(S) with `ureq` (rustls, no
//! OpenSSL), resuming a partial `.part` with a `Range` request (a server that ignores
//! the range answers 200 and the download starts over), or copied from a local mirror
//! folder. Timeouts: connecting, and a stall (no byte for [`stall_timeout`]) end the
//! download with an error naming the URL; what arrived stays in `.part` for the next
//! try.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use terrabench_core::progress::Progress;

use super::error::{FetchError, FetchResult};

/// Where files are read from: a base URL or a folder laid out as the source's tree.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Base {
    /// `http://` or `https://` base, ending with `/`.
    Http(String),
    /// A local folder.
    Folder(PathBuf),
}

impl Base {
    /// A URL (`http://`, `https://`) or else a folder.
    pub fn parse(s: &str) -> Base {
        if s.starts_with("http://") || s.starts_with("https://") {
            Base::Http(super::with_slash(s))
        } else {
            Base::Folder(PathBuf::from(s))
        }
    }

    /// The base joined with `key` (a mirror of several sources holds each under its key).
    pub fn join(&self, key: &str) -> Base {
        match self {
            Base::Http(url) => Base::Http(super::with_slash(&format!("{url}{key}"))),
            Base::Folder(dir) => Base::Folder(dir.join(key)),
        }
    }

    /// Where `path` (relative to the source's root) is read from, as shown in messages.
    pub fn locate(&self, path: &str) -> String {
        match self {
            Base::Http(url) => format!("{url}{path}"),
            Base::Folder(dir) => dir.join(path).display().to_string(),
        }
    }
}

/// How long a download may receive nothing before it is abandoned:
/// `TERRABENCH_FETCH_TIMEOUT_S` seconds, default 60.
pub fn stall_timeout() -> Duration {
    let s = std::env::var("TERRABENCH_FETCH_TIMEOUT_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| *s > 0.0)
        .unwrap_or(60.0);
    Duration::from_secs_f64(s)
}

/// Downloads files for one fetch (one HTTP agent, shared by the download threads).
pub struct Downloader {
    agent: ureq::Agent,
    stall: Duration,
}

impl Default for Downloader {
    fn default() -> Self {
        Downloader::new()
    }
}

impl Downloader {
    /// An agent with the connect and stall timeouts; status codes are handled here, not
    /// turned into errors by the client.
    pub fn new() -> Downloader {
        // rustls with the ring provider (no OpenSSL, no aws-lc C build); ring is
        // deprecated only for lacking post-quantum key exchange, which a download of public
        // files does not need.
        #[allow(deprecated)]
        let _ = rustls::crypto::ring::default_provider().install_default();
        let stall = stall_timeout();
        let agent = ureq::Agent::config_builder()
            .timeout_connect(Some(Duration::from_secs(30)))
            .timeout_per_read(Some(stall))
            .http_status_as_error(false)
            .build()
            .into();
        Downloader { agent, stall }
    }

    /// Appends `path`'s missing bytes (from `base`) to `part`; returns the bytes
    /// transferred. `expected` is the size, where known.
    pub fn fetch(
        &self,
        base: &Base,
        path: &str,
        part: &Path,
        expected: Option<u64>,
        progress: &dyn Progress,
    ) -> FetchResult<u64> {
        let have = std::fs::metadata(part).map_or(0, |m| m.len());
        if expected.is_some_and(|n| have >= n) {
            return Ok(0); // complete (or too long: verification deletes it)
        }
        match base {
            Base::Folder(dir) => copy_local(&dir.join(path), part, progress),
            Base::Http(_) => self.http(&base.locate(path), part, have, progress),
        }
    }

    fn http(&self, url: &str, part: &Path, have: u64, progress: &dyn Progress) -> FetchResult<u64> {
        let mut req = self.agent.get(url);
        if have > 0 {
            req = req.header("Range", format!("bytes={have}-"));
        }
        let resp = req.call().map_err(|e| self.transport(url, e))?;
        let status = resp.status().as_u16();
        let append = match status {
            206 => true,
            200 => false,
            // The range starts at or past the end: the partial copy is not a prefix.
            416 if have > 0 => {
                std::fs::remove_file(part).map_err(|e| FetchError::io(part, e))?;
                return self.http(url, part, 0, progress);
            }
            _ => {
                return Err(FetchError::Http {
                    url: url.into(),
                    status,
                })
            }
        };
        let length: Option<u64> = resp
            .headers()
            .get("content-length")
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.parse().ok());
        let mut out = open_part(part, append)?;
        if append {
            progress.inc(have);
        }
        let mut body = resp.into_body().into_reader();
        let got = copy(&mut body, &mut out, part, progress)
            .map_err(|e| e.unwrap_or_else(|e| self.body_error(url, e)))?;
        out.sync_all().map_err(|e| FetchError::io(part, e))?;
        if let Some(n) = length.filter(|&n| got < n) {
            return Err(FetchError::Transport {
                url: url.into(),
                message: format!("the connection closed after {got} of {n} bytes"),
            });
        }
        Ok(got)
    }

    fn transport(&self, url: &str, e: ureq::Error) -> FetchError {
        match e {
            ureq::Error::Timeout(_) => self.stalled(url),
            ureq::Error::Io(io) => self.body_error(url, io),
            other => FetchError::Transport {
                url: url.into(),
                message: other.to_string(),
            },
        }
    }

    fn body_error(&self, url: &str, e: std::io::Error) -> FetchError {
        let timed_out = e.kind() == std::io::ErrorKind::TimedOut
            || e.get_ref()
                .and_then(|inner| inner.downcast_ref::<ureq::Error>())
                .is_some_and(|u| matches!(u, ureq::Error::Timeout(_)));
        if timed_out {
            return self.stalled(url);
        }
        FetchError::Transport {
            url: url.into(),
            message: e.to_string(),
        }
    }

    fn stalled(&self, url: &str) -> FetchError {
        FetchError::Stalled {
            url: url.into(),
            timeout_s: self.stall.as_secs_f64().ceil() as u64,
        }
    }
}

fn open_part(part: &Path, append: bool) -> FetchResult<std::fs::File> {
    std::fs::OpenOptions::new()
        .create(true)
        .write(true)
        .append(append)
        .truncate(!append)
        .open(part)
        .map_err(|e| FetchError::io(part, e))
}

/// Copies `from` into `to` counting bytes on `progress`. A read error is returned as
/// `Err(Err(io))` for the caller to name; a write error is named here (`Err(Ok(..))`).
fn copy(
    from: &mut dyn Read,
    to: &mut std::fs::File,
    to_path: &Path,
    progress: &dyn Progress,
) -> Result<u64, Result<FetchError, std::io::Error>> {
    let mut buf = vec![0u8; 1 << 16];
    let mut total = 0u64;
    loop {
        let n = match from.read(&mut buf) {
            Ok(0) => return Ok(total),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Err(e)),
        };
        to.write_all(&buf[..n])
            .map_err(|e| Ok(FetchError::io(to_path, e)))?;
        total += n as u64;
        progress.inc(n as u64);
    }
}

/// A mirror folder's file copied into `part` (from the start).
fn copy_local(src: &Path, part: &Path, progress: &dyn Progress) -> FetchResult<u64> {
    let mut from = std::fs::File::open(src).map_err(|e| FetchError::io(src, e))?;
    let mut out = open_part(part, false)?;
    let n = copy(&mut from, &mut out, part, progress)
        .map_err(|e| e.unwrap_or_else(|e| FetchError::io(src, e)))?;
    out.sync_all().map_err(|e| FetchError::io(part, e))?;
    Ok(n)
}
