//! What a file is, by its magic bytes: the formats whose [`Importer::magic`] says how
//! their files start (ROS 1 bags `#ROSBAG V2.0\n`, <http://wiki.ros.org/Bags/Format/2.0>;
//! MCAP files `\x89MCAP0\r\n`, <https://mcap.dev/spec#magic>). Used by `--format auto`
//! ([`detect`]) and by each importer to say which `--format` a file given to the wrong
//! one needs.

use std::io::Read;
use std::path::{Path, PathBuf};

use super::registry::{Importer, Magic};
use super::{relative_path, IMPORTERS};
use crate::error::{Error, Result};

/// What a file is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FileKind {
    /// A file of this importer's format.
    Of(&'static Importer),
    /// Another version of this importer's container (e.g. a ROS 1 bag of format 1.2),
    /// which it does not read.
    OtherVersion(&'static Importer, String),
    /// A file of zero bytes.
    Empty,
    /// Anything else.
    Unknown,
}

/// The importers detected by magic bytes, with their magic.
fn detected() -> impl Iterator<Item = (&'static Importer, &'static Magic)> {
    IMPORTERS
        .iter()
        .filter_map(|i| i.magic.as_ref().map(|m| (i, m)))
}

/// `neither A nor B` of the detected formats' nouns (`not A` for one).
fn none_of_the_detected() -> String {
    let nouns: Vec<&str> = detected().map(|(_, m)| m.noun).collect();
    match nouns[..] {
        [one] => format!("not {one}"),
        _ => format!("neither {}", nouns.join(" nor ")),
    }
}

/// The magic of `importer`, which it has when a [`FileKind`] names it.
fn magic_of(importer: &Importer) -> &Magic {
    importer
        .magic
        .as_ref()
        .expect("file kinds name importers detected by their magic")
}

impl FileKind {
    /// Whether this is a file of the format `name`.
    pub fn is(&self, name: &str) -> bool {
        matches!(self, FileKind::Of(i) if i.name == name)
    }

    /// The file kind in words.
    pub fn describe(&self) -> String {
        match self {
            FileKind::Of(i) => {
                let m = magic_of(i);
                format!("is {} ({})", m.noun, m.detail)
            }
            FileKind::OtherVersion(i, v) => format!("is {} of format {v}", magic_of(i).noun),
            FileKind::Empty => "is empty (0 bytes)".into(),
            FileKind::Unknown => format!("is {}", none_of_the_detected()),
        }
    }

    /// What to do with it.
    pub fn hint(&self) -> String {
        match self {
            FileKind::Of(i) => format!("use --format {}", i.name),
            FileKind::OtherVersion(i, _) => {
                magic_of(i).other_versions.map_or("", |o| o.1).to_string()
            }
            FileKind::Empty => "nothing to import".into(),
            FileKind::Unknown => "truncated or corrupt file, or another format".into(),
        }
    }
}

/// The kind of a file from its first bytes (16 are enough).
pub fn kind_of(head: &[u8]) -> FileKind {
    if head.is_empty() {
        return FileKind::Empty;
    }
    if let Some((i, _)) = detected().find(|(_, m)| head.starts_with(m.bytes)) {
        return FileKind::Of(i);
    }
    for (i, m) in detected() {
        if let Some(rest) = m.other_versions.and_then(|o| head.strip_prefix(o.0)) {
            let version: String = rest
                .iter()
                .take_while(|&&b| b != b'\n')
                .map(|&b| b as char)
                .collect();
            return FileKind::OtherVersion(i, version);
        }
    }
    FileKind::Unknown
}

/// The kind of the file at `path`, from its first bytes.
pub fn sniff(path: &Path) -> Result<FileKind> {
    let mut head = Vec::with_capacity(16);
    std::fs::File::open(path)
        .and_then(|f| f.take(16).read_to_end(&mut head))
        .map_err(|e| Error::io(path, e))?;
    Ok(kind_of(&head))
}

/// What `--format auto` does, for `convert --help`: the formats it recognises, with
/// their files' extensions.
pub fn auto_help() -> String {
    let formats: Vec<String> = detected()
        .map(|(_, m)| format!("{} (`.{}`)", m.noun, m.extension))
        .collect();
    format!(
        "Detect the format by the files' first bytes: {}, one file or a folder of them. \
         Other layouts need their --format.",
        formats.join(" or ")
    )
}

/// The importer of a source for `--format auto`: a file by its magic bytes, a folder by
/// the files with a detected format's extension it holds (all of one format). A source
/// with none is a usage error listing the formats to name.
pub fn detect(src: &Path) -> Result<&'static Importer> {
    let meta = std::fs::metadata(src).map_err(|e| Error::io(src, e))?;
    let files = if meta.is_file() {
        vec![(String::new(), src.to_path_buf())]
    } else {
        let extensions: Vec<&str> = detected().map(|(_, m)| m.extension).collect();
        find_files(src, &extensions)?
    };
    let mut found: Option<(&'static Importer, FileKind, &Path)> = None;
    for (_, path) in &files {
        let kind = sniff(path)?;
        let importer = match kind {
            FileKind::Of(i) => i,
            FileKind::OtherVersion(..) | FileKind::Empty | FileKind::Unknown if meta.is_file() => {
                return Err(Error::invalid(
                    path,
                    format!("{} ({})", kind.describe(), kind.hint()),
                ))
            }
            // A folder's stray file: its importer reports it.
            FileKind::OtherVersion(..) | FileKind::Empty | FileKind::Unknown => continue,
        };
        match &found {
            None => found = Some((importer, kind, path)),
            Some((first, first_kind, first_path)) if *first != importer => {
                return Err(Error::invalid(
                    src,
                    format!(
                        "holds files of two formats ({} {}, {} {}): convert them apart, with \
                         --format {} and --format {}",
                        first_path.display(),
                        first_kind.describe(),
                        path.display(),
                        kind.describe(),
                        first.name,
                        importer.name
                    ),
                ))
            }
            Some(_) => {}
        }
    }
    found.map(|f| f.0).ok_or_else(|| {
        let named: Vec<&str> = IMPORTERS
            .iter()
            .filter(|i| i.magic.is_none())
            .map(|i| i.name)
            .collect();
        Error::Usage(format!(
            "{}: holds {}, so its format cannot be detected; pass --format ({})",
            src.display(),
            none_of_the_detected(),
            named.join(", ")
        ))
    })
}

/// Files under `src` (recursively) ending in one of `extensions`, sorted.
pub(crate) fn find_files(src: &Path, extensions: &[&str]) -> Result<Vec<(String, PathBuf)>> {
    let mut out = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))? {
            let path = entry.map_err(|e| Error::io(&dir, e))?.path();
            if path.is_dir() {
                stack.push(path);
            } else if path
                .extension()
                .is_some_and(|e| extensions.iter().any(|x| e == *x))
            {
                out.push((relative_path(src, &path), path));
            }
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::importers::{mcap, ros1};

    #[test]
    fn magic_bytes_name_the_format() {
        assert_eq!(
            kind_of(b"#ROSBAG V2.0\n\x00\x00"),
            FileKind::Of(&ros1::IMPORTER)
        );
        assert_eq!(kind_of(b"\x89MCAP0\r\n"), FileKind::Of(&mcap::IMPORTER));
        assert_eq!(
            kind_of(b"#ROSBAG V1.2\n"),
            FileKind::OtherVersion(&ros1::IMPORTER, "1.2".into())
        );
        assert_eq!(kind_of(b""), FileKind::Empty);
        assert_eq!(kind_of(b"PK\x03\x04"), FileKind::Unknown);
        assert_eq!(
            FileKind::Of(&ros1::IMPORTER).describe(),
            "is a ROS 1 bag (#ROSBAG V2.0)"
        );
        assert_eq!(
            FileKind::Of(&ros1::IMPORTER).hint(),
            "use --format ros1-bag"
        );
        assert_eq!(
            FileKind::Unknown.describe(),
            "is neither an MCAP file nor a ROS 1 bag"
        );
        assert!(FileKind::OtherVersion(&ros1::IMPORTER, "1.2".into())
            .hint()
            .contains("rosbag reindex"));
    }
}
