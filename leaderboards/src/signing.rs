//! Signed reproduction records: ed25519 signatures in minisign's format (Denis, "Minisign",
//! <https://jedisct1.github.io/minisign/>: an ed25519 signature over the BLAKE2b-512 hash
//! of the data, and a second one over that signature and a trusted comment), so the
//! `minisign` tool checks them too (`minisign -V -p KEY.pub -m MESSAGE`).
//!
//! A signature covers the message the board builds for an attempt ([`crate::board::attempt_message`]): board (its benchmark id), entry,
//! prediction file hash, recipe hash, code version, CPU, verdict and the largest
//! probability difference, who and when. The maintainers' public keys are the files
//! `*.pub` of a folder ([`Keyring`], `leaderboards/keys/` for the published boards); a
//! level above re-scored counts only with a signature by one of them (`docs/trust.md`).

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

use minisign::{KeyPair, PublicKey, PublicKeyBox, SecretKey, SecretKeyBox, SignatureBox};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// File extension of a public key.
pub const PUBLIC_EXT: &str = "pub";

/// File extension of a secret key.
pub const SECRET_EXT: &str = "key";

/// A signature on a record: the signing key's id and minisign's signature text.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Signature {
    /// Key id as minisign prints it (16 upper-case hex digits).
    pub key_id: String,
    /// The whole `.minisig` text (untrusted comment, signature, trusted comment, global
    /// signature).
    pub minisig: String,
}

/// The public keys a board trusts: every `*.pub` file of one folder, by file stem.
#[derive(Debug, Clone, Default)]
pub struct Keyring {
    dir: PathBuf,
    keys: Vec<(String, PublicKey)>,
}

impl Keyring {
    /// Every `*.pub` in `dir`, sorted by name; a missing folder is an empty keyring (no
    /// level above re-scored then verifies). A file that is not a minisign public key is
    /// an error naming it.
    pub fn load(dir: &Path) -> Result<Keyring> {
        let mut keys = Vec::new();
        let listing = match std::fs::read_dir(dir) {
            Ok(l) => l,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(Keyring {
                    dir: dir.to_path_buf(),
                    keys,
                })
            }
            Err(source) => {
                return Err(Error::Io {
                    path: dir.to_path_buf(),
                    source,
                })
            }
        };
        let mut paths: Vec<PathBuf> = listing
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == PUBLIC_EXT))
            .collect();
        paths.sort();
        for path in paths {
            let text = std::fs::read_to_string(&path).map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?;
            let key = PublicKeyBox::from_string(&text)
                .and_then(PublicKeyBox::into_public_key)
                .map_err(|e| Error::format(&path, format!("not a minisign public key: {e}")))?;
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
            keys.push((stem.unwrap_or_default(), key));
        }
        Ok(Keyring {
            dir: dir.to_path_buf(),
            keys,
        })
    }

    /// The folder the keys were read from.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The name (file stem) of the listed key that made `signature` over `message`, or
    /// why none did: no listed key has its id, or the signature does not verify (the
    /// record changed after signing, or the signature was forged).
    pub fn check(
        &self,
        message: &[u8],
        signature: &Signature,
    ) -> std::result::Result<&str, String> {
        let sig = SignatureBox::from_string(&signature.minisig)
            .map_err(|e| format!("the signature does not parse ({e})"))?;
        let (name, key) = self
            .keys
            .iter()
            .find(|(_, k)| key_id(k.keynum()) == key_id(sig.keynum()))
            .ok_or_else(|| {
                format!(
                    "it is signed by key {}, which is not listed in {}",
                    key_id(sig.keynum()),
                    self.dir.display()
                )
            })?;
        minisign::verify(key, &sig, Cursor::new(message), true, false, false)
            .map_err(|_| "the signature does not match the record (changed after signing?)")?;
        Ok(name)
    }
}

/// The key id minisign prints for `keynum` (little-endian u64, upper-case hex).
fn key_id(keynum: &[u8]) -> String {
    let mut b = [0u8; 8];
    b.copy_from_slice(&keynum[..8]);
    format!("{:016X}", u64::from_le_bytes(b))
}

/// Makes a key pair `dir/NAME.key` (secret, unencrypted, created new with mode 0600 on
/// Unix: never overwritten) and `dir/NAME.pub`; returns both paths. The secret key is
/// protected by its file's permissions only: keep it off shared disks.
pub fn keygen(dir: &Path, name: &str) -> Result<(PathBuf, PathBuf)> {
    crate::entry_name::EntryName::check("key name", name)?;
    let pair = KeyPair::generate_unencrypted_keypair()
        .map_err(|e| Error::format(dir, format!("generating a key pair: {e}")))?;
    let (secret, public) = (
        dir.join(format!("{name}.{SECRET_EXT}")),
        dir.join(format!("{name}.{PUBLIC_EXT}")),
    );
    if public.exists() {
        return Err(Error::rejected(format!(
            "{}: exists; a key pair is never overwritten (choose another name)",
            public.display()
        )));
    }
    let comment = format!("terrabench key {name}");
    let sk_box = pair
        .sk
        .to_box(Some(&comment))
        .map_err(|e| Error::format(&secret, e.to_string()))?;
    let pk_box = pair
        .pk
        .to_box()
        .map_err(|e| Error::format(&public, e.to_string()))?;
    write_new_private(&secret, sk_box.to_string().as_bytes())?;
    crate::write_atomic(&public, pk_box.to_string().as_bytes())?;
    Ok((secret, public))
}

/// Creates `path` (refusing an existing file), readable by its owner only on Unix.
fn write_new_private(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut opts = std::fs::OpenOptions::new();
    opts.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        opts.mode(0o600);
    }
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = opts.open(path).map_err(io)?;
    f.write_all(bytes).and_then(|_| f.sync_all()).map_err(io)
}

/// Signs `message` with the secret key file `secret` (made by [`keygen`]).
pub fn sign(secret: &Path, message: &[u8], trusted_comment: &str) -> Result<Signature> {
    let text = std::fs::read_to_string(secret).map_err(|source| Error::Io {
        path: secret.to_path_buf(),
        source,
    })?;
    let sk = SecretKeyBox::from_string(&text)
        .and_then(SecretKey::from_unencrypted_box)
        .map_err(|e| {
            Error::format(
                secret,
                format!("not an unencrypted minisign secret key: {e}"),
            )
        })?;
    let sig = minisign::sign(None, &sk, Cursor::new(message), Some(trusted_comment), None)
        .map_err(|e| Error::format(secret, format!("signing: {e}")))?;
    Ok(Signature {
        key_id: key_id(sig.keynum()),
        minisig: sig.into_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keygen_sign_check_and_tamper() {
        let dir = tempfile::tempdir().unwrap();
        let (secret, public) = keygen(dir.path(), "alice").unwrap();
        assert!(keygen(dir.path(), "alice").is_err(), "never overwritten");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&secret).unwrap().permissions().mode();
            assert_eq!(mode & 0o777, 0o600);
        }
        let sig = sign(&secret, b"record", "terrabench").unwrap();
        let ring = Keyring::load(dir.path()).unwrap();
        assert_eq!(ring.check(b"record", &sig), Ok("alice"));
        assert!(ring
            .check(b"recorD", &sig)
            .unwrap_err()
            .contains("does not match"));
        // A key that is not listed.
        let other = tempfile::tempdir().unwrap();
        let (s2, _) = keygen(other.path(), "mallory").unwrap();
        let forged = sign(&s2, b"record", "terrabench").unwrap();
        assert!(ring
            .check(b"record", &forged)
            .unwrap_err()
            .contains("not listed"));
        assert!(Keyring::load(&dir.path().join("none"))
            .unwrap()
            .check(b"record", &sig)
            .is_err());
        std::fs::write(public, "junk").unwrap();
        assert!(Keyring::load(dir.path()).is_err());
    }
}
