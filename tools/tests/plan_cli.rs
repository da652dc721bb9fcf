//! `vnplv plan` and `vnplv route` as a user runs them.

mod common;

use common::{halifax, one_error_line, scratch, vnplv};

#[test]
fn plan_prints_its_numbers_and_route_uses_the_table() {
    let dir = scratch("plan");
    std::fs::copy(halifax().join("map.bin"), dir.join("map.bin")).unwrap();
    let o = vnplv(&[
        "plan",
        "--map",
        dir.to_str().unwrap(),
        "--json",
        "--lengths",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["nodes", "edges", "floyd_ms", "table_bytes"] {
        assert!(s[key].as_f64().unwrap() > 0.0, "{key} in {s}");
    }
    assert_eq!(s["lattice"], serde_json::json!([100, 75]));
    let n = s["nodes"].as_u64().unwrap();
    let bytes = std::fs::metadata(dir.join("waypoints.bin")).unwrap().len();
    assert_eq!(bytes, s["table_bytes"].as_u64().unwrap());
    assert!(bytes > n * n * 2, "lengths section present");
    assert!(
        !s["pockets"].as_array().unwrap().is_empty(),
        "Halifax has pockets and says so"
    );

    let png = dir.join("route.png");
    let o = vnplv(&[
        "route",
        "--map",
        dir.to_str().unwrap(),
        "--from",
        "-63.633,44.695",
        "--to",
        "-63.515,44.592",
        "--json",
        "--png",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = r["waypoints"].as_array().unwrap();
    assert!(w.len() >= 3);
    let first = w[0].as_array().unwrap();
    assert!((first[0].as_f64().unwrap() + 63.633).abs() < 1e-6);
    // Bedford Basin to the harbour mouth through the Narrows: 15–20 km of water.
    let m = r["length_m"].as_f64().unwrap();
    assert!((15_000.0..20_000.0).contains(&m), "{m}");
    assert!(r["length_deg"].as_f64().unwrap() > 0.1);
    assert!(m <= r["path_length_m"].as_f64().unwrap());
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn bad_input_gives_one_line_and_a_nonzero_exit() {
    let dir = scratch("bad");
    let h = halifax();
    let h = h.to_str().unwrap();
    let d = dir.to_str().unwrap();
    assert!(one_error_line(&vnplv(&["plan", "--map", d])).contains("map.bin"));
    assert!(one_error_line(&vnplv(&["plan", "--map", h, "--grid-deg=-1"])).contains("grid-deg"));
    assert!(
        one_error_line(&vnplv(&["plan", "--map", h, "--grid-deg", "0.0002"]))
            .contains("too many water nodes")
    );
    assert!(
        one_error_line(&vnplv(&["plan", "--map", h, "--grid-deg", "0.000001"]))
            .contains("too large")
    );
    // 50,000 x 37,500 cells, within 65,535 a side: 5.6 GB were allocated before the node
    // count refused it.
    assert!(
        one_error_line(&vnplv(&["plan", "--map", h, "--grid-deg", "0.000004"]))
            .contains("4194304 cells")
    );
    // A lattice so coarse that one cell is water wrote a table no route can use.
    let coarse = scratch("coarse");
    std::fs::copy(halifax().join("map.bin"), coarse.join("map.bin")).unwrap();
    let c = coarse.to_str().unwrap();
    assert!(
        one_error_line(&vnplv(&["plan", "--map", c, "--grid-deg", "5"]))
            .contains("a route needs two")
    );
    assert!(!coarse.join("waypoints.bin").exists());
    std::fs::remove_dir_all(&coarse).unwrap();
    let route = |dir: &str, from: &str, to: &str| {
        vnplv(&["route", "--map", dir, "--from", from, "--to", to])
    };
    let land = one_error_line(&route(h, "-63.68,44.60", "-63.515,44.592"));
    assert!(land.contains("origin is on land"), "{land}");
    let off = one_error_line(&route(h, "-63.633,44.695", "-60.0,44.5"));
    assert!(
        off.contains("destination is on land or off the map"),
        "{off}"
    );
    // The Northwest Arm's head is a pocket the planner reports.
    let pocket = one_error_line(&route(h, "-63.633,44.695", "-63.6060,44.6339"));
    assert!(pocket.contains("no route"), "{pocket}");
    std::fs::copy(halifax().join("map.bin"), dir.join("map.bin")).unwrap();
    let missing = one_error_line(&route(d, "-63.633,44.695", "-63.515,44.592"));
    assert!(
        missing.contains("waypoints.bin") && missing.contains("vnplv plan"),
        "{missing}"
    );
    std::fs::write(dir.join("waypoints.bin"), b"VNPLVWPT").unwrap();
    assert!(one_error_line(&route(d, "-63.633,44.695", "-63.515,44.592")).contains("truncated"));
    // A table planned on another map is refused.
    let other = scratch("other");
    let o = vnplv(&[
        "map",
        "build",
        "--coastline",
        &format!("{h}/coastline.geojson"),
        "--bbox",
        "-63.69,44.58,-63.49,44.73",
        "--cell-m",
        "25",
        "--out",
        other.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    std::fs::copy(halifax().join("waypoints.bin"), other.join("waypoints.bin")).unwrap();
    let mismatch = one_error_line(&route(
        other.to_str().unwrap(),
        "-63.633,44.695",
        "-63.515,44.592",
    ));
    assert!(mismatch.contains("planned on map"), "{mismatch}");
    let o = vnplv(&["route", "--map", h, "--from", "1,2,3", "--to", "0,0"]);
    assert!(!o.status.success() && !String::from_utf8_lossy(&o.stderr).contains("panicked"));
    // NaN was refused as "outside lon -180..180".
    let nan = one_error_line(&route(h, "NaN,44.6", "-63.515,44.592"));
    assert!(nan.contains("not a number"), "{nan}");
    std::fs::remove_dir_all(dir).unwrap();
    std::fs::remove_dir_all(other).unwrap();
}

#[test]
fn plan_and_route_have_help() {
    for args in [&["plan", "--help"][..], &["route", "--help"]] {
        let o = vnplv(args);
        assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("Usage"));
    }
}

#[test]
fn a_point_across_a_one_column_channel_snaps_to_its_nodes() {
    // With every node in one lattice column the cell estimate had nothing to fit and took
    // 1 m a column: a point 5 m east of the nodes was estimated five columns away, and route
    // said no node was in reach.
    let dir = scratch("channel");
    let land = dir.join("land.geojson");
    let rect = |w: f64, e: f64| {
        format!(
            r#"{{"type":"Feature","properties":{{}},"geometry":{{"type":"Polygon","coordinates":[[[{w},0],[{e},0],[{e},0.01],[{w},0.01],[{w},0]]]}}}}"#
        )
    };
    std::fs::write(
        &land,
        format!(
            r#"{{"type":"FeatureCollection","features":[{},{}],"coverage":[0,0,0.04,0.01]}}"#,
            rect(0.0, 0.0202),
            rect(0.0218, 0.04)
        ),
    )
    .unwrap();
    let map = dir.join("map");
    let d = map.to_str().unwrap();
    let steps: [&[&str]; 2] = [
        &[
            "map",
            "build",
            "--coastline",
            land.to_str().unwrap(),
            "--bbox",
            "0,0,0.04,0.01",
            "--cell-m",
            "10",
            "--buffer-m",
            "0",
            "--out",
            d,
        ],
        &["plan", "--map", d, "--grid-deg", "0.002", "--json"],
    ];
    for args in steps {
        let o = vnplv(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for from in [
        "0.021,0.001",
        "0.02105,0.001",
        "0.0205,0.001",
        "0.0215,0.001",
    ] {
        let o = vnplv(&["route", "--map", d, "--from", from, "--to", "0.021,0.009"]);
        assert!(
            o.status.success(),
            "from {from}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}
