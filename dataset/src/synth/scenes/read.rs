//! Reads a scenes folder back: the manifest, each scene's image and mask (decoded PNG)
//! and its IMU runs, checked against each other (sizes, mask values, sample counts).

use std::path::Path;

use super::{SceneEntry, SceneManifest, MANIFEST};
use crate::{Error, Result};

/// Linear accelerations of one IMU run (m/s², body frame: x forward, y left, z up).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneImu {
    /// Forward specific force.
    pub ax: Vec<f64>,
    /// Lateral specific force.
    pub ay: Vec<f64>,
    /// Vertical specific force.
    pub az: Vec<f64>,
}

/// One scene in memory.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Its manifest entry (id, light, terrains with their truth).
    pub entry: SceneEntry,
    /// Interleaved RGB8, row-major, `size × size` pixels.
    pub rgb: Vec<u8>,
    /// Terrain index (into `entry.terrains`) of every pixel.
    pub mask: Vec<u8>,
    /// IMU run of each terrain, in `entry.terrains` order.
    pub imu: Vec<SceneImu>,
}

/// Reads every scene of the folder `dir` written by [`super::generate`].
pub fn read_scenes(dir: &Path) -> Result<Vec<Scene>> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let manifest: SceneManifest = serde_json::from_str(&text)
        .map_err(|e| Error::invalid(&path, format!("not a scenes manifest: {e}")))?;
    if manifest.scenes.is_empty() {
        return Err(Error::invalid(&path, "no scenes in the manifest"));
    }
    manifest
        .scenes
        .into_iter()
        .map(|entry| read_scene(dir, entry))
        .collect()
}

fn read_scene(dir: &Path, entry: SceneEntry) -> Result<Scene> {
    let rgb = read_png(&dir.join(&entry.image), entry.size, true)?;
    let mask = read_png(&dir.join(&entry.mask), entry.size, false)?;
    let mask_path = dir.join(&entry.mask);
    if let Some(&v) = mask.iter().find(|&&v| v as usize >= entry.terrains.len()) {
        return Err(Error::invalid(
            &mask_path,
            format!(
                "mask value {v} but the scene has {} terrains",
                entry.terrains.len()
            ),
        ));
    }
    let imu = entry
        .terrains
        .iter()
        .map(|t| read_imu(&dir.join(&t.imu)))
        .collect::<Result<Vec<_>>>()?;
    Ok(Scene {
        entry,
        rgb,
        mask,
        imu,
    })
}

fn read_png(path: &Path, size: usize, rgb: bool) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| Error::invalid(path, format!("not a PNG image: {e}")))?;
    if (img.width() as usize, img.height() as usize) != (size, size) {
        return Err(Error::invalid(
            path,
            format!(
                "image is {}×{}, the manifest says {size}×{size}",
                img.width(),
                img.height()
            ),
        ));
    }
    Ok(if rgb {
        img.into_rgb8().into_raw()
    } else {
        img.into_luma8().into_raw()
    })
}

fn read_imu(path: &Path) -> Result<SceneImu> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines();
    if lines.next() != Some("t_s,ax,ay,az,wx,wy,wz") {
        return Err(Error::parse(
            path,
            1,
            "expected the header t_s,ax,ay,az,wx,wy,wz",
        ));
    }
    let mut imu = SceneImu {
        ax: Vec::new(),
        ay: Vec::new(),
        az: Vec::new(),
    };
    for (i, line) in lines.enumerate() {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::parse(path, i + 2, e.to_string()))?;
        if v.len() != 7 || v.iter().any(|x| !x.is_finite()) {
            return Err(Error::parse(path, i + 2, "expected 7 finite numbers"));
        }
        imu.ax.push(v[1]);
        imu.ay.push(v[2]);
        imu.az.push(v[3]);
    }
    if imu.ax.is_empty() {
        return Err(Error::invalid(path, "no IMU samples"));
    }
    Ok(imu)
}
