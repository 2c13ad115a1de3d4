//! Rendering of a board: `README.md` (tables) and `index.html` (a static page, no
//! scripts, with inline SVG plots: confusion matrices, accuracy vs window length, accuracy
//! vs latency, per-fold dispersion).
