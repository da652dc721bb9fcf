//! The `vnplv map` commands as a user runs them: on the shipped Halifax data, on the paper's own
//! land layer, and on bad input.

mod common;

use common::{halifax, one_error_line, scratch, vnplv};

fn paper_shapefile() -> Option<std::path::PathBuf> {
    common::paper_data().map(|d| d.join("HalifaxBuffer50m2.shp"))
}

/// `vnplv map compare --map MAP --shapefile LAYER [extra…]`.
fn compare(map: &std::path::Path, layer: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let args = [
        "map",
        "compare",
        "--map",
        map.to_str().unwrap(),
        "--shapefile",
    ];
    vnplv(&[&args[..], &[layer.to_str().unwrap()], extra].concat())
}

fn assert_clean_failure(out: &std::process::Output, needle: &str) {
    let line = one_error_line(out);
    assert!(
        line.contains(needle),
        "{line:?} does not mention {needle:?}"
    );
}

#[test]
fn the_shipped_map_is_what_map_build_makes() {
    let out = scratch("rebuild");
    let o = vnplv(&[
        "map",
        "build",
        "--coastline",
        halifax().join("coastline.geojson").to_str().unwrap(),
        "--bbox",
        "-63.69,44.58,-63.49,44.73",
        "--buffer-m",
        "50",
        "--cell-m",
        "20",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("note: the land layer covers"), "{stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["width"], 795);
    assert_eq!(summary["height"], 834);
    for f in ["map.bin", "map.json", "land.geojson", "map.png"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(halifax().join(f)).unwrap(),
            "{f} differs from the shipped one: regenerate data/halifax (see its README)"
        );
    }
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn a_layer_clipped_at_the_box_itself_is_noted() {
    // Imported at the box itself, the layer held no land just outside it, and the buffer that
    // land would reach into the edge cells with was silently missing.
    let dir = scratch("no-margin");
    let coast = std::fs::read_to_string(halifax().join("coastline.geojson")).unwrap();
    let tight = coast.replace(
        r#""coverage":[-63.71,44.56,-63.47,44.75]"#,
        r#""coverage":[-63.69,44.58,-63.49,44.73]"#,
    );
    assert_ne!(tight, coast, "the shipped coastline covers a margin");
    let layer = dir.join("tight.geojson");
    std::fs::write(&layer, tight).unwrap();
    let o = vnplv(&[
        "map",
        "build",
        "--coastline",
        layer.to_str().unwrap(),
        "--bbox",
        "-63.69,44.58,-63.49,44.73",
        "--out",
        dir.join("map").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("note: the land layer covers"), "{stderr}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn another_maps_land_layer_is_refused_not_sailed() {
    // The simulator's colliders come from land.geojson and were never checked against
    // map.bin: another map's layer sailed with its shores in the wrong places.
    let dir = scratch("land-mismatch");
    for f in ["map.bin", "waypoints.bin", "land.geojson"] {
        std::fs::copy(halifax().join(f), dir.join(f)).unwrap();
    }
    let land = std::fs::read_to_string(dir.join("land.geojson")).unwrap();
    assert!(
        land.contains("\"map_checksum\":\"0x"),
        "map build names the map"
    );
    let mut other = String::new();
    let mut rest = land.as_str();
    while let Some(i) = rest.find("\"map_checksum\":\"0x") {
        let at = i + "\"map_checksum\":\"0x".len();
        other.push_str(&rest[..at]);
        other.push_str("00000001");
        rest = &rest[at + 8..];
    }
    other.push_str(rest);
    // Each layer in turn beside Halifax's map.bin, refused with its reason.
    let refused = |layer: &str, why: &str| {
        std::fs::write(dir.join("land.geojson"), layer).unwrap();
        let args = ["--policy", "greedy", "--missions-per-bin", "1"];
        let o = vnplv(&[&["eval", "--map", dir.to_str().unwrap()][..], &args].concat());
        assert_clean_failure(&o, why);
    };
    refused(&other, "belongs to the map with checksum 0x00000001");
    // A layer naming no map was accepted beside any: an empty one sailed with no land at all.
    refused(
        r#"{"type":"FeatureCollection","features":[]}"#,
        "names no map_checksum",
    );
    refused(
        &land.replace("\"map_checksum\":", "\"was\":"),
        "names no map_checksum",
    );
    // Nor one naming the right map with its polygons cut out: it sailed through those shores.
    let mut v: serde_json::Value = serde_json::from_str(&land).unwrap();
    v["features"].as_array_mut().unwrap().remove(0);
    let cut = v.to_string();
    assert!(cut.contains("map_checksum") && cut.len() < land.len());
    refused(&cut, "its polygons are not the ones map build wrote");
    refused(
        &land.replace("\"land_checksum\":", "\"was\":"),
        "names no land_checksum",
    );
    // Nor a vertex that is no lon/lat.
    let far = land.replacen("[-63.", "[-963.", 1);
    assert_ne!(far, land);
    refused(&far, "is not a lon/lat");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn halifax_agrees_with_the_papers_land_layer() {
    let Some(shp) = paper_shapefile() else {
        eprintln!("skipped: ../shared/data/paper-halifax is not beside the workspace");
        return;
    };
    let o = compare(&halifax(), &shp, &["--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (water, land, agree) = (
        c["water_iou"].as_f64().unwrap(),
        c["land_iou"].as_f64().unwrap(),
        c["agree"].as_f64().unwrap(),
    );
    // Pinned: measured 0.821 / 0.964 / 0.969 with cells that touch land counted as land; by
    // cell centres it is 0.834 / 0.966 / 0.971, and an independent measurement with other tools
    // gave 0.83 / 0.97 / 97%.
    assert!(water >= 0.80, "water IoU {water}");
    assert!((water - 0.821).abs() < 0.01, "water IoU moved: {water}");
    assert!((land - 0.964).abs() < 0.01, "land IoU moved: {land}");
    assert!((agree - 0.969).abs() < 0.01, "agreement moved: {agree}");
}

#[test]
fn the_papers_shapefile_builds_a_map_too() {
    let Some(shp) = paper_shapefile() else {
        eprintln!("skipped: ../shared/data/paper-halifax is not beside the workspace");
        return;
    };
    let out = scratch("paper");
    // The paper's layer is buffered already: no second buffer.
    let bbox = "-63.69,44.58,-63.49,44.73";
    let s = summary(&map_build_with(&shp, bbox, &out, &["--buffer-m", "0"]));
    let water = s["water_fraction"].as_f64().unwrap();
    assert!((0.10..0.25).contains(&water), "water fraction {water}");
    // Compared with itself (by cell centres), the map's touch rule covers every land cell and
    // adds only the cells the coast grazes.
    let o = compare(&out, &shp, &["--json"]);
    let c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(c["land_only_in_other"], 0, "{c}");
    assert!(c["agree"].as_f64().unwrap() > 0.99, "{c}");
    std::fs::remove_dir_all(out).unwrap();
}

/// A land layer of open sea covering `coverage` (`W,S,E,N`), written into `dir`.
fn open_sea(dir: &std::path::Path, coverage: &str) -> std::path::PathBuf {
    let sea = dir.join("sea.geojson");
    let text = format!(r#"{{"type":"FeatureCollection","features":[],"coverage":[{coverage}]}}"#);
    std::fs::write(&sea, text).unwrap();
    sea
}

/// `vnplv map build --coastline LAYER --bbox BBOX --out OUT --json`.
fn map_build(layer: &std::path::Path, bbox: &str, out: &std::path::Path) -> std::process::Output {
    map_build_with(layer, bbox, out, &[])
}

/// The same with `extra` options.
fn map_build_with(
    layer: &std::path::Path,
    bbox: &str,
    out: &std::path::Path,
    extra: &[&str],
) -> std::process::Output {
    let args = [
        "map",
        "build",
        "--coastline",
        layer.to_str().unwrap(),
        "--bbox",
        bbox,
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    vnplv(&[&args[..], extra].concat())
}

/// The summary a build that succeeded printed.
fn summary(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn a_covered_box_without_land_is_open_water() {
    // A layer with no polygon was refused ("no land polygons"), so open sea could not be
    // mapped: with its coverage, no polygon means no land.
    let dir = scratch("open-sea");
    let sea = open_sea(&dir, "-62.95,44.0,-62.9,44.04");
    let out = dir.join("map");
    let build = || map_build(&sea, "-62.95,44.0,-62.9,44.04", &out);
    let o = build();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["water_fraction"], 1.0);
    // With no feature to carry the map's checksum, the layer named no map, and was sailed
    // beside Halifax's map.bin with no land at all.
    let beside = dir.join("beside-halifax");
    std::fs::create_dir_all(&beside).unwrap();
    for f in ["map.bin", "waypoints.bin"] {
        std::fs::copy(halifax().join(f), beside.join(f)).unwrap();
    }
    std::fs::copy(out.join("land.geojson"), beside.join("land.geojson")).unwrap();
    let o = vnplv(&[
        "eval",
        "--map",
        beside.to_str().unwrap(),
        "--policy",
        "greedy",
        "--missions-per-bin",
        "1",
    ]);
    assert_clean_failure(&o, "belongs to the map with checksum");
    // Without a coverage, an empty layer is more likely a wrong file.
    std::fs::write(&sea, r#"{"type":"FeatureCollection","features":[]}"#).unwrap();
    assert_clean_failure(&build(), "holds no polygon");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_layer_imported_for_a_box_wider_than_a_map_builds_a_map_inside_it() {
    // `import-gshhs` takes a box up to 2° a side and writes its coverage with the margin
    // around it; `map build` read that coverage as a map's box and refused it as too wide,
    // whatever box was asked of it.
    let dir = scratch("wide-coverage");
    let sea = open_sea(&dir, "-64.52,43.98,-62.48,45.52");
    let o = map_build(&sea, "-63.0,44.0,-62.95,44.04", &dir.join("map"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn land_past_the_box_inside_the_grids_corner_is_charted() {
    // The grid is the metre rectangle around the box; at 1° a side its north-east corner
    // reaches about 0.009° east of the box, past the pad land was clipped to, and land there
    // was charted as water. A square of it, 0.0075° to 0.0085° east of the box.
    let dir = scratch("grid-corner");
    let layer = dir.join("corner.geojson");
    let square = "[[-62.9925,44.9955],[-62.9915,44.9955],[-62.9915,44.9995],[-62.9925,44.9995],[-62.9925,44.9955]]";
    let text = format!(
        r#"{{"type":"FeatureCollection","coverage":[-64.02,43.98,-62.98,45.02],"features":[{{"type":"Feature","properties":{{}},"geometry":{{"type":"Polygon","coordinates":[{square}]}}}}]}}"#
    );
    std::fs::write(&layer, text).unwrap();
    let extra = ["--buffer-m", "0", "--cell-m", "100"];
    let s = summary(&map_build_with(
        &layer,
        "-64,44,-63,45",
        &dir.join("map"),
        &extra,
    ));
    assert!(s["water_fraction"].as_f64().unwrap() < 1.0, "{s}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_build_into_the_folder_of_its_own_land_layer_is_refused() {
    // `--coastline DIR/land.geojson --out DIR` replaced the layer it read with its buffered
    // land, exiting 0.
    let dir = scratch("own-layer");
    let layer = dir.join("land.geojson");
    std::fs::copy(halifax().join("land.geojson"), &layer).unwrap();
    let before = std::fs::read(&layer).unwrap();
    let o = map_build(&layer, "-63.60,44.64,-63.58,44.66", &dir);
    assert_clean_failure(&o, "a file --out would replace");
    assert_eq!(std::fs::read(&layer).unwrap(), before);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_input_gives_one_line_and_a_nonzero_exit() {
    let dir = scratch("bad");
    let coast = halifax().join("coastline.geojson");
    let coast = coast.to_str().unwrap();
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let build = |coastline: &str, bbox: &str| {
        vnplv(&[
            "map",
            "build",
            "--coastline",
            coastline,
            "--bbox",
            bbox,
            "--out",
            out,
        ])
    };
    // A negative number read as an unknown flag ("unexpected argument '-5' found").
    let negative = vnplv(&[
        "map",
        "build",
        "--coastline",
        coast,
        "--bbox",
        "-63.69,44.58,-63.49,44.73",
        "--buffer-m",
        "-50",
        "--out",
        out,
    ]);
    assert_clean_failure(&negative, "--buffer-m must be within");
    // A layer of another place compared as land IoU 0 with a zero exit.
    let elsewhere = dir.join("elsewhere.geojson");
    std::fs::write(
        &elsewhere,
        r#"{"type":"Polygon","coordinates":[[[10,10],[10.1,10],[10.1,10.1],[10,10]]]}"#,
    )
    .unwrap();
    let o = compare(&halifax(), &elsewhere, &[]);
    assert_clean_failure(&o, "none of its land lies in the map's box");
    let missing = dir.join("nope.geojson");
    assert_clean_failure(
        &build(missing.to_str().unwrap(), "-63.69,44.58,-63.49,44.73"),
        "No such file",
    );
    let text = dir.join("land.txt");
    std::fs::write(&text, "hello").unwrap();
    assert_clean_failure(
        &build(text.to_str().unwrap(), "-63.69,44.58,-63.49,44.73"),
        "unknown land layer format",
    );
    let broken = dir.join("broken.geojson");
    std::fs::write(&broken, "{\"type\": \"FeatureCollection\", \"features\": [").unwrap();
    assert_clean_failure(
        &build(broken.to_str().unwrap(), "-63.69,44.58,-63.49,44.73"),
        "not valid GeoJSON",
    );
    let fake_shp = dir.join("fake.shp");
    std::fs::write(&fake_shp, [0u8; 50]).unwrap();
    assert_clean_failure(
        &build(fake_shp.to_str().unwrap(), "-63.69,44.58,-63.49,44.73"),
        "fake.shp",
    );
    assert_clean_failure(
        &build(coast, "10,10,10.1,10.1"),
        "outside the coastline data",
    );
    // Past the box the coastline was imported for, land was charted as water (78 % of a
    // box reaching 0.1° beyond it "navigable"), and planned across.
    assert_clean_failure(
        &build(coast, "-63.8,44.5,-63.4,44.8"),
        "reaches beyond the coastline data, which cover -63.71,44.56,-63.47,44.75",
    );
    let bad_coverage = dir.join("bad-coverage.geojson");
    std::fs::write(
        &bad_coverage,
        r#"{"type":"FeatureCollection","features":[],"coverage":[1,2,"x",4]}"#,
    )
    .unwrap();
    assert_clean_failure(
        &build(bad_coverage.to_str().unwrap(), "1,2,1.1,2.1"),
        "\"coverage\" must be [west, south, east, north]",
    );
    // Entirely inland, west of the harbour: no water once buffered.
    assert_clean_failure(
        &build(coast, "-63.68,44.60,-63.66,44.62"),
        "no navigable water",
    );
    let o = build(coast, "1,2,3");
    assert!(!o.status.success() && !String::from_utf8_lossy(&o.stderr).contains("panicked"));
    let o = compare(&dir, std::path::Path::new(coast), &[]);
    assert_clean_failure(&o, "map.bin");
    let junk_map = dir.join("junk.bin");
    std::fs::write(&junk_map, b"VNPLVMAP but not really").unwrap();
    let o = compare(&junk_map, std::path::Path::new(coast), &[]);
    assert_clean_failure(&o, "truncated");
    let o = vnplv(&[
        "map",
        "import-gshhs",
        "--gshhs",
        dir.to_str().unwrap(),
        "--bbox",
        "-63.69,44.58,-63.49,44.73",
        "--out",
        out,
    ]);
    assert_clean_failure(&o, "gshhs_f.dat");
    // `--out` onto the package's own point file replaced it (85 MB) with the GeoJSON.
    let package = dir.join("package");
    std::fs::create_dir_all(&package).unwrap();
    for f in ["gshhs_f.dat", "gshhsmeta_f.dat"] {
        std::fs::write(package.join(f), b"x").unwrap();
    }
    let data = package.join("gshhs_f.dat");
    let o = vnplv(&[
        "map",
        "import-gshhs",
        "--gshhs",
        package.to_str().unwrap(),
        "--bbox",
        "-63.69,44.58,-63.49,44.73",
        "--out",
        data.to_str().unwrap(),
    ]);
    assert_clean_failure(&o, "is an input");
    assert_eq!(std::fs::read(&data).unwrap(), b"x");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn every_command_has_help() {
    for args in [
        &["--help"][..],
        &["map", "--help"],
        &["map", "import-gshhs", "--help"],
        &["map", "build", "--help"],
        &["map", "compare", "--help"],
        &["plan", "--help"],
        &["route", "--help"],
        &["eval", "--help"],
        &["run", "--help"],
        &["soak", "--help"],
        &["chart", "--help"],
        &["bench", "--help"],
        &["bench", "sim", "--help"],
        &["bench", "controller", "--help"],
        &["bench", "ipc", "--help"],
        &["policy", "--help"],
        &["policy", "blob", "--help"],
    ] {
        let o = vnplv(args);
        assert!(o.status.success(), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("Usage"),
            "{args:?}"
        );
    }
}
