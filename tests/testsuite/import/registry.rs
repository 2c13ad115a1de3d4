//! `convert` is driven by the importer registry: `--format` offers exactly the registered
//! importers with their help, and every importer's flags are in `convert --help`.

use terrabench_dataset::importers::{ImportFlag, IMPORTERS};
use terrabench_e2e::terrabench_ok;

#[test]
fn convert_help_offers_every_registered_format_and_flag() {
    let help = terrabench_ok(&["convert", "--help"]);
    // clap folds long help lines; compare on single spaces.
    let flat = help.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains("auto:"), "{help}");
    for importer in IMPORTERS {
        assert!(
            flat.contains(&format!("{}:", importer.name)),
            "{}",
            importer.name
        );
        let first_words: Vec<&str> = importer.help.split_whitespace().take(4).collect();
        assert!(
            flat.contains(&first_words.join(" ")),
            "help of {}",
            importer.name
        );
    }
    for flag in ImportFlag::ALL {
        assert!(
            flat.contains(flag.flag()),
            "{} not in convert --help",
            flag.flag()
        );
    }
}
