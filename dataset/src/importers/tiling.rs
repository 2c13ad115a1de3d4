//! How an image importer cuts images into tiles (`convert --tiles COLSxROWS`): an option
//! of the registry's [`super::registry::ImportOptions`] that the image-folder importer
//! applies, kept apart so the registry depends on no importer.

/// How images are cut into tiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tiling {
    /// `cols × rows` tiles of `⌊width / cols⌋ × ⌊height / rows⌋` pixels each.
    Grid {
        /// Tiles per row.
        cols: u32,
        /// Rows of tiles.
        rows: u32,
    },
    /// Tiles of `width × height` pixels, as many as fit (`⌊W / width⌋ × ⌊H / height⌋`).
    Size {
        /// Tile width in pixels.
        width: u32,
        /// Tile height in pixels.
        height: u32,
    },
}

impl Tiling {
    /// `(cols, rows, tile width, tile height)` for an image of `w × h` pixels, or why it
    /// cannot be cut.
    pub fn grid_for(self, w: u32, h: u32) -> std::result::Result<(u32, u32, u32, u32), String> {
        match self {
            Tiling::Grid { cols, rows } => {
                if cols == 0 || rows == 0 {
                    return Err(format!("tile grid {cols}×{rows} has no tiles"));
                }
                if w < cols || h < rows {
                    return Err(format!(
                        "image of {w}×{h} pixels is smaller than the tile grid {cols}×{rows}"
                    ));
                }
                Ok((cols, rows, w / cols, h / rows))
            }
            Tiling::Size { width, height } => {
                if width == 0 || height == 0 {
                    return Err(format!("tile size {width}×{height} is empty"));
                }
                if w < width || h < height {
                    return Err(format!(
                        "image of {w}×{h} pixels is smaller than one tile of {width}×{height}"
                    ));
                }
                Ok((w / width, h / height, width, height))
            }
        }
    }
}
