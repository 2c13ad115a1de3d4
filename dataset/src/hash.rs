//! SHA-256 helpers: shard checksums and the content hashes of manifests and split files.

use sha2::{Digest, Sha256};

/// Lower-case hex SHA-256 of `bytes`, prefixed `sha256:` (the form stored in files).
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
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
}
