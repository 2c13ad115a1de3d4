use super::*;

#[test]
fn every_entry_parses_and_names_a_real_importer() {
    let names: Vec<&str> = entries().iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["borealtc", "husky-robot-localization", "vulpi"]);
    let vulpi = entry("vulpi").unwrap();
    assert_eq!(vulpi.files.len(), 36);
    assert_eq!(vulpi.importer().name, "csv-runs");
    assert_eq!(
        vulpi.source.base_url(),
        "https://raw.githubusercontent.com/norlab-ulaval/BorealTC/\
         fe64e386694528899db299e78a859dcab82f6b01/"
    );
    assert_eq!(vulpi.source.mirror_key(), "norlab-ulaval/BorealTC");
    let boreal = entry("borealtc").unwrap();
    // Four files are pinned by their git blob id only.
    assert_eq!(boreal.known_bytes().1, 4);
    assert!(boreal.files.iter().all(|f| f.git_blob.is_some()));
    let husky = entry("husky-robot-localization").unwrap();
    assert_eq!(husky.files[0].size, Some(1_470_835));
}

#[test]
fn an_unknown_name_lists_the_known_ones() {
    let e = entry("vulpy").unwrap_err().to_string();
    assert_eq!(
        e,
        "no dataset \"vulpy\" in the catalogue (known: borealtc, husky-robot-localization, vulpi)"
    );
}

#[test]
fn bad_entries_are_refused_naming_the_file() {
    let good = include_str!("../../catalogue/husky-robot-localization.toml");
    for (from, to, msg) in [
        (
            "format = \"ros1-bag\"",
            "format = \"rosbag\"",
            "is not an importer",
        ),
        (
            "1cb953379378d13b3e0935ed73d0c7407bd80543",
            "1cb9533",
            "not a full 40-digit",
        ),
        (
            "path = \"test/test1.bag\"",
            "path = \"../test1.bag\"",
            "must be relative",
        ),
        (
            "format = \"ros1-bag\"",
            "format = \"ros1-bag\"\nskip_incomplete = true",
            "--skip-incomplete applies",
        ),
    ] {
        let text = good.replace(from, to);
        let e = parse_entry("x.toml", &text).unwrap_err().to_string();
        assert!(e.starts_with("x.toml: ") && e.contains(msg), "{e}");
    }
}
