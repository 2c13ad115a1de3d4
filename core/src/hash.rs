//! SHA-256 helpers: shard checksums and the content hashes of manifests and split files.

use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

use sha2::{Digest, Sha256};

/// Lower-case hex SHA-256 of `bytes`, prefixed `sha256:` (the form stored in files).
pub fn sha256_hex(bytes: &[u8]) -> String {
    prefixed_hex(&Sha256::digest(bytes))
}

/// Size in bytes and SHA-256 (as [`sha256_hex`] gives it) of the file at `path`, read in
/// 1 MiB blocks so a shard of any size is hashed in bounded memory.
pub fn sha256_file(path: &Path) -> std::io::Result<(u64, String)> {
    let mut file = File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut len = 0u64;
    loop {
        let n = match file.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        hasher.update(&buf[..n]);
        len += n as u64;
    }
    Ok((len, prefixed_hex(&hasher.finalize())))
}

/// A writer that hashes what it passes on: a shard's size and SHA-256 as it is written,
/// without reading the file back.
pub struct HashingWriter<W> {
    inner: W,
    hasher: Sha256,
    len: u64,
}

impl<W: Write> HashingWriter<W> {
    /// Wraps `inner`.
    pub fn new(inner: W) -> Self {
        HashingWriter {
            inner,
            hasher: Sha256::new(),
            len: 0,
        }
    }

    /// The inner writer, the bytes written and their SHA-256 (as [`sha256_hex`] gives it).
    pub fn finish(self) -> (W, u64, String) {
        (self.inner, self.len, prefixed_hex(&self.hasher.finalize()))
    }
}

impl<W: Write> Write for HashingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.hasher.update(&buf[..n]);
        self.len += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// `sha256:` followed by the lower-case hex of `digest`.
fn prefixed_hex(digest: &[u8]) -> String {
    let mut out = String::with_capacity(7 + 64);
    out.push_str("sha256:");
    for b in digest {
        out.push_str(&format!("{b:02x}"));
    }
    out
}

/// Hash of a serializable document: SHA-256 of its compact `serde_json` serialization.
///
/// Callers blank the document's own hash field first, so the hash covers everything else.
pub fn json_hash<T: serde::Serialize>(doc: &T) -> String {
    let bytes = serde_json::to_vec(doc).expect("manifest types always serialize");
    sha256_hex(&bytes)
}

#[cfg(test)]
mod tests {
    #[test]
    fn matches_sha256sum() {
        // printf 'abc' | sha256sum
        assert_eq!(
            super::sha256_hex(b"abc"),
            "sha256:ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn streamed_file_hash_is_the_in_memory_one() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        // Longer than one read block, and not a multiple of it.
        let bytes: Vec<u8> = (0..(3 << 20) + 17).map(|i| (i % 251) as u8).collect();
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(
            super::sha256_file(&path).unwrap(),
            (bytes.len() as u64, super::sha256_hex(&bytes))
        );
    }

    #[test]
    fn hashing_writer_gives_the_hash_of_what_it_wrote() {
        use std::io::Write;
        let bytes: Vec<u8> = (0..100_000).map(|i| (i % 253) as u8).collect();
        let mut w = super::HashingWriter::new(Vec::new());
        for chunk in bytes.chunks(777) {
            w.write_all(chunk).unwrap();
        }
        let (inner, len, digest) = w.finish();
        assert_eq!(inner, bytes);
        assert_eq!(
            (len, digest),
            (bytes.len() as u64, super::sha256_hex(&bytes))
        );
    }
}
