//! `image-folder` importer: the scikit-image textures (flat layout, one class per file),
//! whole and tiled 4×4, written and reopened; class-folder layout and bad input.

use std::path::Path;

use terrabench_core::NoProgress;
use terrabench_dataset::importers::image_folder::ImageFolderLayout::{self, Auto, Classes, Flat};
use terrabench_dataset::importers::image_folder::{
    decode_luma8, import_image_folder, ImageFolderOptions, Tiling, TILE_PERIOD_NS,
};
use terrabench_dataset::manifest::Recording;
use terrabench_dataset::{write_dataset, Dataset, Error, SensorKind, SensorTable};
use terrabench_e2e::test_data;

fn opts(tiles: Option<Tiling>, layout: ImageFolderLayout) -> ImageFolderOptions {
    ImageFolderOptions {
        name: "textures".into(),
        version: "1".into(),
        tiles,
        layout,
        classes: Default::default(),
    }
}

fn import_and_open(src: &Path, out: &Path, o: &ImageFolderOptions) -> Dataset {
    let imported = import_image_folder(src, o, &NoProgress).unwrap();
    write_dataset(out, false, imported.manifest, &imported.tables).unwrap();
    Dataset::open(out).unwrap()
}

#[test]
fn skimage_textures_whole_and_tiled() {
    let Some(src) = test_data("textures/skimage") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();

    // Whole images: the original bytes, unchanged.
    let whole = import_and_open(&src, &tmp.path().join("whole"), &opts(None, Auto));
    let m = &whole.manifest;
    assert_eq!(m.classes, ["brick", "grass", "gravel"]);
    let ids: Vec<&str> = m.recordings.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, ["brick", "grass", "gravel"]);
    assert_eq!(m.import.format, "image-folder");
    let spec = m.sensor(SensorKind::Image).unwrap();
    assert!(spec.images && spec.channels.is_empty());
    assert_eq!(spec.nominal_rate_hz, 1.0);
    let t = whole.table(SensorKind::Image).unwrap();
    assert_eq!(t.len(), 3);
    let img = t.images.as_ref().unwrap();
    for (r, rec) in m.recordings.iter().enumerate() {
        let original = std::fs::read(src.join(format!("{}.png", rec.id))).unwrap();
        assert_eq!(img.data(r), &original[..], "{} stored unchanged", rec.id);
        assert_eq!((img.width[r], img.height[r]), (512, 512));
        assert_eq!(img.format[r], "png");
        assert_eq!(t.t_ns[r], 0);
        assert_eq!((rec.start_ns, rec.end_ns), (0, TILE_PERIOD_NS));
        assert_eq!(rec.sources[0].path, format!("{}.png", rec.id));
    }
    assert_eq!(m.labels.len(), 3);
    assert!(m.labels.iter().all(|l| l.class == l.recording));

    // Tiled 4×4: 16 PNG tiles of 128×128 per image, t = k s, pixels equal the crops.
    let grid = Some(Tiling::Grid { cols: 4, rows: 4 });
    let tiled = import_and_open(&src, &tmp.path().join("tiled"), &opts(grid, Flat));
    let tt = tiled.table(SensorKind::Image).unwrap();
    assert_eq!(tt.len(), 3 * 16);
    for (r, rec) in tiled.manifest.recordings.iter().enumerate() {
        assert_tiles_are_crops(tt, rec, img.data(r));
    }
    // Same tiles by tile size.
    let by_size = import_image_folder(
        &src,
        &opts(
            Some(Tiling::Size {
                width: 128,
                height: 128,
            }),
            Auto,
        ),
        &NoProgress,
    )
    .unwrap();
    assert_eq!(by_size.tables[0].images, tt.images);
}

/// Asserts recording `rec` of the tiled `table` holds the 16 tiles of 128×128 of the
/// 512×512 image `original`, row by row, at 1 s apart.
fn assert_tiles_are_crops(table: &SensorTable, rec: &Recording, original: &[u8]) {
    let timg = table.images.as_ref().unwrap();
    let rows = table.rows_of(&rec.id).unwrap();
    assert_eq!(rows.len(), 16);
    assert_eq!(rec.sensors[&SensorKind::Image].samples, 16);
    assert_eq!(rec.end_ns, 16 * TILE_PERIOD_NS);
    let (w, h, full) = decode_luma8(original).unwrap();
    assert_eq!((w, h), (512, 512));
    for (k, row) in rows.enumerate() {
        assert_eq!(table.t_ns[row], k as i64 * TILE_PERIOD_NS);
        assert_eq!((timg.width[row], timg.height[row]), (128, 128));
        assert_eq!(timg.format[row], "png");
        let (tw, th, px) = decode_luma8(timg.data(row)).unwrap();
        assert_eq!((tw, th), (128, 128), "decoded tile size");
        let (c0, r0) = ((k % 4) * 128, (k / 4) * 128);
        for y in 0..128 {
            let src_row = &full[(r0 + y) * 512 + c0..(r0 + y) * 512 + c0 + 128];
            assert_eq!(&px[y * 128..(y + 1) * 128], src_row, "tile {k} row {y}");
        }
    }
}

fn tiny_png(path: &Path, w: u32, h: u32) {
    std::fs::write(path, terrabench_e2e::gray_png(w, h, 0)).unwrap();
}

fn message(e: Error) -> String {
    e.to_string()
}

/// A source of two class folders with two tiny images each (and a stray text file).
fn class_folders(src: &Path) {
    for (class, files) in [
        ("ASPHALT", ["a.png", "b.PNG"]),
        ("GRASS", ["a.png", "c.png"]),
    ] {
        std::fs::create_dir_all(src.join(class)).unwrap();
        for f in files {
            tiny_png(&src.join(class).join(f), 12, 9);
        }
    }
    std::fs::write(src.join("GRASS").join("notes.txt"), "ignored").unwrap();
}

/// The error of importing `src` with `tiles` and `layout`.
fn import_error(src: &Path, tiles: Option<Tiling>, layout: ImageFolderLayout) -> String {
    message(import_image_folder(src, &opts(tiles, layout), &NoProgress).unwrap_err())
}

#[test]
fn class_folders_are_the_classes_and_tiles_cut_them() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    class_folders(&src);
    let ds = import_and_open(&src, &tmp.path().join("out"), &opts(None, Auto));
    assert_eq!(ds.manifest.classes, ["ASPHALT", "GRASS"]);
    let ids: Vec<&str> = ds
        .manifest
        .recordings
        .iter()
        .map(|r| r.id.as_str())
        .collect();
    assert_eq!(ids, ["ASPHALT/a", "ASPHALT/b", "GRASS/a", "GRASS/c"]);
    let (w, h, px) = decode_luma8(ds.tables[0].images.as_ref().unwrap().data(0)).unwrap();
    assert_eq!((w, h, px[13]), (12, 9, 2));
    // 12×9 cut into 5×2 tiles: 2×4 pixels each, remainders dropped.
    let grid = Some(Tiling::Grid { cols: 5, rows: 2 });
    let tiled = import_image_folder(&src, &opts(grid, Classes), &NoProgress).unwrap();
    let img = tiled.tables[0].images.as_ref().unwrap();
    assert_eq!(img.width.len(), 4 * 10);
    assert!(img.width.iter().all(|&w| w == 2) && img.height.iter().all(|&h| h == 4));
    // Image smaller than the tile grid.
    let e = import_error(&src, Some(Tiling::Grid { cols: 13, rows: 2 }), Auto);
    assert!(e.contains("smaller than the tile grid 13×2"), "{e}");
    assert!(e.contains("ASPHALT/a.png"), "{e}");
}

#[test]
fn bad_image_folders_name_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    class_folders(&src);
    // Corrupt image: random bytes named .png.
    let bad = src.join("GRASS").join("z.png");
    let noise: Vec<u8> = (0..999u32).map(|i| (i * 7919 % 251) as u8).collect();
    std::fs::write(&bad, noise).unwrap();
    let e = import_error(&src, None, Auto);
    assert!(
        e.contains("GRASS/z.png") && e.contains("not a PNG or JPEG"),
        "{e}"
    );
    // A truncated PNG (valid header, missing data).
    let mut trunc = terrabench_e2e::gray_png(12, 9, 0);
    trunc.truncate(40);
    std::fs::write(&bad, trunc).unwrap();
    let e = import_error(&src, None, Auto);
    assert!(
        e.contains("GRASS/z.png") && e.contains("corrupt png image"),
        "{e}"
    );
    std::fs::remove_file(&bad).unwrap();
    // Empty class folder.
    std::fs::create_dir(src.join("SAND")).unwrap();
    std::fs::write(src.join("SAND").join("readme.md"), "x").unwrap();
    let e = import_error(&src, None, Auto);
    assert!(e.contains("SAND") && e.contains("holds no image"), "{e}");
    std::fs::remove_dir_all(src.join("SAND")).unwrap();
    // Images next to class folders: ambiguous under auto-detection.
    tiny_png(&src.join("loose.png"), 4, 4);
    assert!(import_error(&src, None, Auto).contains("both images"));
    // Explicit flat layout takes only the loose file.
    let flat = import_image_folder(&src, &opts(None, Flat), &NoProgress).unwrap();
    assert_eq!(flat.manifest.classes, ["loose"]);
    // Same stem twice in one class.
    std::fs::remove_file(src.join("loose.png")).unwrap();
    tiny_png(&src.join("GRASS").join("a.jpg"), 4, 4);
    assert!(import_error(&src, None, Auto).contains("GRASS/a"));
    // Empty source folder.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert!(import_error(&empty, None, Auto).contains("no images found"));
}
