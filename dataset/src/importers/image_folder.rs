//! `--format image-folder`: a folder of PNG / JPEG images, labelled by where they lie.
//!
//! Two layouts, chosen by [`ImageFolderLayout`] (auto-detected by default):
//!
//! * **classes**: `SRC/<CLASS>/<stem>.png|jpg|jpeg`. Each image becomes the recording
//!   `<CLASS>/<stem>`, labelled `<CLASS>`. A class folder without images is an error.
//! * **flat**: `SRC/<stem>.png|jpg|jpeg` (e.g. one texture per class, as in
//!   the scikit-image texture photographs). Each image becomes the recording `<stem>`, labelled
//!   with the class `<stem>`.
//!
//! Auto-detection picks *flat* when `SRC` holds image files directly and *classes*
//! otherwise; images directly in `SRC` next to class folders is an error. Extensions are
//! matched case-insensitively, other files are ignored, and folders whose name starts
//! with `.` are skipped.
//!
//! Every image is decoded once to check it (a corrupt file is an error naming it). The
//! recording holds one `image` sensor, with no scalar channels:
//!
//! * without tiling, one sample at `t_ns = 0` whose bytes are the original file,
//!   unchanged (format `png` or `jpeg`, from the file's content);
//! * with tiling ([`Tiling`]), the image is cut into a grid of equal tiles, read row by
//!   row (top row left to right first); tile `k` is sample `k` at `t_ns = k × 1 s`,
//!   re-encoded as PNG (lossless, same colour type as the decoded source). Pixels that do
//!   not fill a whole tile (the right and bottom remainders) are dropped.
//!
//! The sensor's nominal rate is therefore 1 Hz by convention ([`TILE_PERIOD_NS`]), and a
//! recording spans `[0, tiles × 1 s)`, labelled over all of it.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use image::{DynamicImage, ImageFormat};
use rayon::prelude::*;

use super::classes::ClassSelection;
use super::registry::{write_imported, ImportFlag, ImportOptions, Importer};
pub use super::tiling::Tiling;
use super::{relative_path, Imported};
use crate::assembly::{add_images, Assembly};
use crate::error::{Error, Result};
use crate::manifest::{ImportInfo, SensorKind, SensorSpec, Skipped, SourceFile};
use crate::shards::{ImageColumn, SensorTable};
use terrabench_core::hash::sha256_hex;
use terrabench_core::progress::Progress;

/// The image-folder importer (`--format image-folder`), in memory.
pub const IMPORTER: Importer = Importer {
    name: "image-folder",
    help: "Image folders `SRC/<CLASS>/*.png|jpg` (or images directly in SRC, class = stem).",
    flags: &[
        ImportFlag::Tiles,
        ImportFlag::Classes,
        ImportFlag::ExcludeClass,
    ],
    magic: None,
    streams: false,
    import: |src, opts: &ImportOptions, output, progress| {
        let opts = ImageFolderOptions {
            name: opts.name.clone(),
            version: opts.version.clone(),
            tiles: opts.tiles,
            layout: ImageFolderLayout::Auto,
            classes: opts.classes.clone(),
        };
        write_imported(import_image_folder(src, &opts, progress)?, output)
    },
};

/// Time between consecutive tiles of one image (1 s): the image sensor's nominal rate is
/// 1 Hz.
pub const TILE_PERIOD_NS: i64 = 1_000_000_000;

/// Nominal rate of the image sensor (one sample, or tile, per second).
pub const NOMINAL_RATE_HZ: f64 = 1.0;

/// File extensions read as images (lower case).
pub const EXTENSIONS: [&str; 3] = ["png", "jpg", "jpeg"];

/// Where the class of an image comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImageFolderLayout {
    /// Flat when `SRC` holds image files directly, class folders otherwise.
    #[default]
    Auto,
    /// `SRC/<CLASS>/<stem>.<ext>`.
    Classes,
    /// `SRC/<stem>.<ext>`: the class is the file stem.
    Flat,
}

/// Options of the image-folder importer.
#[derive(Debug, Clone)]
pub struct ImageFolderOptions {
    /// Dataset name.
    pub name: String,
    /// Dataset version.
    pub version: String,
    /// Cut every image into tiles; `None` stores each image whole and unchanged.
    pub tiles: Option<Tiling>,
    /// Where classes come from.
    pub layout: ImageFolderLayout,
    /// Which class folders to read (class-folder layout only).
    pub classes: ClassSelection,
}

/// One image file found under the source folder.
#[derive(Debug, Clone)]
struct Found {
    /// Path relative to the source folder, `/`-separated.
    rel: String,
    path: PathBuf,
    class: String,
    id: String,
}

/// One decoded image file: its samples.
struct Decoded {
    sha256: String,
    images: ImageColumn,
}

/// True when `path` has one of [`EXTENSIONS`] (any case).
pub fn is_image_file(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// Checks that `bytes` (the content of `path`) are a PNG or JPEG image and decodes it;
/// returns the image and its format name (`png` or `jpeg`).
pub(crate) fn decode_image(path: &Path, bytes: &[u8]) -> Result<(DynamicImage, &'static str)> {
    let format = image::guess_format(bytes)
        .map_err(|_| Error::invalid(path, "not a PNG or JPEG image (unrecognised content)"))?;
    let name = match format {
        ImageFormat::Png => "png",
        ImageFormat::Jpeg => "jpeg",
        other => {
            return Err(Error::invalid(
                path,
                format!("{other:?} image: only PNG and JPEG are supported"),
            ))
        }
    };
    let img = image::load_from_memory_with_format(bytes, format)
        .map_err(|e| Error::invalid(path, format!("corrupt {name} image: {e}")))?;
    Ok((img, name))
}

/// Decodes a stored image (any row of an image shard: PNG or JPEG bytes) to 8-bit
/// grayscale: `(width, height, pixels row-major)`.
pub fn decode_luma8(data: &[u8]) -> std::result::Result<(u32, u32, Vec<u8>), String> {
    let img = image::load_from_memory(data).map_err(|e| e.to_string())?;
    let luma = img.into_luma8();
    Ok((luma.width(), luma.height(), luma.into_raw()))
}

/// Decodes a stored image to 8-bit RGB: `(width, height, pixels row-major, RGB
/// interleaved)`.
pub fn decode_rgb8(data: &[u8]) -> std::result::Result<(u32, u32, Vec<u8>), String> {
    let img = image::load_from_memory(data).map_err(|e| e.to_string())?;
    let rgb = img.into_rgb8();
    Ok((rgb.width(), rgb.height(), rgb.into_raw()))
}

/// Imports a folder of images.
pub fn import_image_folder(
    src: &Path,
    opts: &ImageFolderOptions,
    progress: &dyn Progress,
) -> Result<Imported> {
    let (found, skipped) = discover(src, opts)?;
    progress.start(found.len() as u64, "decoding images");
    let decoded: Vec<Result<Decoded>> = found
        .par_iter()
        .map(|f| {
            let d = decode_file(&f.path, opts.tiles);
            progress.inc(1);
            d
        })
        .collect();
    progress.finish();
    let decoded: Vec<Decoded> = decoded.into_iter().collect::<Result<_>>()?;
    Ok(assemble(opts, &found, decoded, skipped))
}

fn file_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn is_hidden(path: &Path) -> bool {
    path.file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with('.'))
}

/// Sorted entries of a folder: (image files, sub-folders), hidden ones left out.
fn list_dir(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    let (mut files, mut dirs) = (Vec::new(), Vec::new());
    for entry in std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        if is_hidden(&path) {
            continue;
        }
        if path.is_dir() {
            dirs.push(path);
        } else if is_image_file(&path) {
            files.push(path);
        }
    }
    files.sort();
    dirs.sort();
    Ok((files, dirs))
}

/// Image files under `src`, sorted by recording id (ids are unique), and the class
/// folders the selection left out.
fn discover(src: &Path, opts: &ImageFolderOptions) -> Result<(Vec<Found>, Vec<Skipped>)> {
    if !src.is_dir() {
        return Err(Error::invalid(src, "not a folder of images"));
    }
    let (top_files, class_dirs) = list_dir(src)?;
    let flat = is_flat(src, opts.layout, &top_files, &class_dirs)?;
    let mut skipped = Vec::new();
    let mut found = if flat {
        if opts.classes != ClassSelection::default() {
            return Err(Error::Usage(format!(
                "{}: --classes / --exclude-class select class folders; this folder is flat \
                 (one class per image)",
                src.display()
            )));
        }
        flat_images(src, top_files)
    } else {
        let named: Vec<(String, PathBuf)> =
            class_dirs.into_iter().map(|d| (dir_name(&d), d)).collect();
        let kept = opts.classes.select(src, named, &mut skipped)?;
        class_images(src, kept.into_iter().map(|k| k.1).collect())?
    };
    if found.is_empty() {
        return Err(Error::invalid(
            src,
            format!(
                "no images found ({} files{})",
                EXTENSIONS.map(|e| format!(".{e}")).join(", "),
                if flat { "" } else { " in class folders" }
            ),
        ));
    }
    found.sort_by(|a, b| a.id.cmp(&b.id));
    for w in found.windows(2) {
        if w[0].id == w[1].id {
            return Err(Error::invalid(
                &w[1].path,
                format!(
                    "gives the recording id {:?} like {} (same file stem)",
                    w[1].id, w[0].rel
                ),
            ));
        }
    }
    Ok((found, skipped))
}

/// A folder's name.
fn dir_name(dir: &Path) -> String {
    dir.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Whether `src` is read with the flat layout: as asked, or for [`ImageFolderLayout::Auto`] when it
/// holds image files (which it must not next to class folders).
fn is_flat(
    src: &Path,
    layout: ImageFolderLayout,
    top_files: &[PathBuf],
    class_dirs: &[PathBuf],
) -> Result<bool> {
    match layout {
        ImageFolderLayout::Flat => Ok(true),
        ImageFolderLayout::Classes => Ok(false),
        ImageFolderLayout::Auto => {
            if !top_files.is_empty() && !class_dirs.is_empty() {
                return Err(Error::invalid(
                    src,
                    format!(
                        "holds both images ({}) and class folders ({}): choose the flat or the class-folder layout",
                        relative_path(src, &top_files[0]),
                        relative_path(src, &class_dirs[0])
                    ),
                ));
            }
            Ok(!top_files.is_empty())
        }
    }
}

/// Flat layout: every image is its own class, named by its stem.
fn flat_images(src: &Path, files: Vec<PathBuf>) -> Vec<Found> {
    files
        .into_iter()
        .map(|path| {
            let stem = file_stem(&path);
            Found {
                rel: relative_path(src, &path),
                class: stem.clone(),
                id: stem,
                path,
            }
        })
        .collect()
}

/// Class-folder layout: the images of every class folder, which must hold some.
fn class_images(src: &Path, class_dirs: Vec<PathBuf>) -> Result<Vec<Found>> {
    let mut found = Vec::new();
    for dir in class_dirs {
        let class = dir_name(&dir);
        let (files, _) = list_dir(&dir)?;
        if files.is_empty() {
            return Err(Error::invalid(
                &dir,
                format!(
                    "class folder {class:?} holds no image ({})",
                    EXTENSIONS.map(|e| format!(".{e}")).join(", ")
                ),
            ));
        }
        for path in files {
            found.push(Found {
                rel: relative_path(src, &path),
                id: format!("{class}/{}", file_stem(&path)),
                class: class.clone(),
                path,
            });
        }
    }
    Ok(found)
}

/// Reads, checks and (when asked) tiles one image file.
fn decode_file(path: &Path, tiling: Option<Tiling>) -> Result<Decoded> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let (img, format) = decode_image(path, &bytes)?;
    let mut images = ImageColumn::new();
    match tiling {
        None => images.push(&bytes, img.width(), img.height(), format),
        Some(tiling) => {
            let (cols, rows, tw, th) = tiling
                .grid_for(img.width(), img.height())
                .map_err(|m| Error::invalid(path, m))?;
            for r in 0..rows {
                for c in 0..cols {
                    let tile = img.crop_imm(c * tw, r * th, tw, th);
                    let mut png = Vec::new();
                    tile.write_to(&mut Cursor::new(&mut png), ImageFormat::Png)
                        .map_err(|e| {
                            Error::invalid(path, format!("encoding tile {c},{r} as PNG: {e}"))
                        })?;
                    images.push(&png, tw, th, "png");
                }
            }
        }
    }
    Ok(Decoded {
        sha256: sha256_hex(&bytes),
        images,
    })
}

/// One recording per image (tiles at 1 s apart), labelled with its class over its span.
fn assemble(
    opts: &ImageFolderOptions,
    found: &[Found],
    decoded: Vec<Decoded>,
    skipped: Vec<Skipped>,
) -> Imported {
    let mut spec = SensorSpec::scalar(SensorKind::Image, NOMINAL_RATE_HZ, Vec::new());
    let mut table = SensorTable::new(SensorKind::Image, Vec::new());
    add_images(&mut spec, &mut table);
    let mut assembly = Assembly::new(vec![spec], vec![table]);
    for (f, d) in found.iter().zip(decoded) {
        let table = &mut assembly.tables[0];
        let n = d.images.len() as i64;
        table.append_rows(&f.id, (0..n).map(|k| k * TILE_PERIOD_NS));
        let column = table.images.as_mut().expect("an image table");
        column.append(&d.images);
        let source = SourceFile {
            path: f.rel.clone(),
            sha256: d.sha256,
        };
        let (start, end) = assembly.add_recording(&f.id, vec![source]);
        assembly.label(&f.id, start, end, &f.class);
    }
    let classes = assembly.label_classes();
    assembly.finish(
        &opts.name,
        &opts.version,
        classes,
        ImportInfo::new(IMPORTER.name, skipped, Vec::new()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids() {
        let g = Tiling::Grid { cols: 4, rows: 3 };
        assert_eq!(g.grid_for(3264, 2448), Ok((4, 3, 816, 816)));
        let s = Tiling::Size {
            width: 816,
            height: 816,
        };
        assert_eq!(s.grid_for(3264, 2448), Ok((4, 3, 816, 816)));
        assert!(g.grid_for(3, 3).is_err());
        assert!(s.grid_for(800, 900).is_err());
        assert!(Tiling::Grid { cols: 0, rows: 1 }.grid_for(10, 10).is_err());
    }
}
