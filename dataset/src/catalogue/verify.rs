//! Checking a file against its catalogue entry: size, SHA-256 and git blob id (the sha1
//! of `blob <size>\0` followed by the content, as `git hash-object` computes it), read
//! once from disk.

use std::io::Read;
use std::path::Path;

use sha2::Digest;

use super::error::{FetchError, FetchResult};
use super::File;

/// The size and checksums of a file's content.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Digests {
    /// Bytes.
    pub size: u64,
    /// SHA-256, hex.
    pub sha256: String,
    /// Git blob id, hex.
    pub git_blob: String,
}

/// Size, SHA-256 and git blob id of the file at `path`.
pub fn digests(path: &Path) -> FetchResult<Digests> {
    let mut f = std::fs::File::open(path).map_err(|e| FetchError::io(path, e))?;
    let size = f.metadata().map_err(|e| FetchError::io(path, e))?.len();
    let mut sha256 = sha2::Sha256::new();
    let mut blob = sha1_smol::Sha1::new();
    blob.update(format!("blob {size}\0").as_bytes());
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf).map_err(|e| FetchError::io(path, e))?;
        if n == 0 {
            break;
        }
        sha256.update(&buf[..n]);
        blob.update(&buf[..n]);
    }
    Ok(Digests {
        size,
        sha256: hex(&sha256.finalize()),
        git_blob: blob.digest().to_string(),
    })
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The first way `got` differs from what `file` pins: (what, expected, got).
pub fn first_difference(file: &File, got: &Digests) -> Option<(&'static str, String, String)> {
    if let Some(size) = file.size {
        if size != got.size {
            return Some(("size", size.to_string(), got.size.to_string()));
        }
    }
    if let Some(sha) = &file.sha256 {
        if *sha != got.sha256 {
            return Some(("sha256", sha.clone(), got.sha256.clone()));
        }
    }
    if let Some(blob) = &file.git_blob {
        if *blob != got.git_blob {
            return Some(("git blob id", blob.clone(), got.git_blob.clone()));
        }
    }
    None
}

/// Checks the file at `path` against `file`; a mismatch deletes it and names the file
/// and `url` it came from.
pub fn verify(path: &Path, file: &File, url: &str) -> FetchResult<Digests> {
    let got = digests(path)?;
    match first_difference(file, &got) {
        None => Ok(got),
        Some((what, expected, got)) => {
            let _ = std::fs::remove_file(path);
            Err(FetchError::Mismatch {
                path: file.path.clone(),
                url: url.to_string(),
                what,
                expected,
                got,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn git_blob_id_is_git_hash_object() {
        // `printf 'hello\n' | git hash-object --stdin`
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, b"hello\n").unwrap();
        let d = digests(&p).unwrap();
        assert_eq!(d.git_blob, "ce013625030ba8dba906f756967f9e9ca394464a");
        assert_eq!(
            d.sha256,
            "5891b5b522d5df086d0ff0b110fbd9d21bb4fc7163af34d08286a2e846f6be03"
        );
        assert_eq!(d.size, 6);
    }

    #[test]
    fn a_mismatch_names_the_file_and_deletes_it() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, b"hellO\n").unwrap();
        let file = File {
            path: "data/x.csv".into(),
            size: Some(6),
            sha256: None,
            git_blob: Some("ce013625030ba8dba906f756967f9e9ca394464a".into()),
        };
        let e = verify(&p, &file, "http://h/data/x.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("data/x.csv (from http://h/data/x.csv): git blob id is"),
            "{e}"
        );
        assert!(!p.exists());
    }
}
