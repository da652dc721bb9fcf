//! The shadow goal and the local view on a synthetic map.

mod common;

use vnplv_controller::interfaces::local_view::{
    BASE_CHANNELS, CHANNEL_GOAL, CHANNEL_LAND, CHANNEL_OBSTACLES, Motion, SHADOW_REACH_CELLS,
    VIEW_AREA, VIEW_CENTRE, VIEW_SIZE, ViewLayout, index,
};
use vnplv_controller::interfaces::{Cell, Contact, LandGrid, Observation};
use vnplv_controller::{ViewBits, ViewError, build_local_view, build_view_bits, shadow_goal};

/// 200 × 200 cells of 20 m, land in the west quarter; the vessel in cell (100, 100).
fn grid() -> &'static LandGrid<'static> {
    let bytes = Box::leak(common::map(200, 200, |c, _| c < 50).into_boxed_slice());
    Box::leak(Box::new(LandGrid::from_bytes(bytes).unwrap()))
}

const V: Cell = Cell { col: 100, row: 100 };

fn at(cells: [f32; 2]) -> [f32; 2] {
    // Cell (100, 100)'s centre is (2010, 2010).
    [2010.0 + 20.0 * cells[0], 2010.0 + 20.0 * cells[1]]
}

#[test]
fn a_goal_inside_the_view_is_itself() {
    let g = grid();
    for off in [
        [0.0, 0.0],
        [10.0, -7.0],
        [-25.0, 25.0],
        [25.0, 0.0],
        [0.0, -25.0],
    ] {
        let s = shadow_goal(g, V, at(off));
        assert!(!s.shadowed, "{off:?}");
        assert_eq!(s.point, at(off));
        assert_eq!(s.offset, [off[0] as i32, off[1] as i32]);
    }
}

#[test]
fn outside_in_every_octant_it_is_the_shadow_on_the_margin() {
    let g = grid();
    let reach = SHADOW_REACH_CELLS as i32;
    for (dx, dy) in [
        (1i32, 0i32),
        (1, 1),
        (0, 1),
        (-1, 1),
        (-1, 0),
        (-1, -1),
        (0, -1),
        (1, -1),
        (3, 1),
        (-1, 3),
        (-3, -2),
        (2, -5),
    ] {
        let far = [dx as f32 * 80.0, dy as f32 * 80.0];
        let s = shadow_goal(g, V, at(far));
        assert!(s.shadowed, "{dx},{dy}");
        assert_eq!(
            s.offset[0].abs().max(s.offset[1].abs()),
            reach,
            "{dx},{dy}: {:?}",
            s.offset
        );
        assert_eq!(
            (s.offset[0].signum(), s.offset[1].signum()),
            (dx.signum(), dy.signum())
        );
        // On the line toward the goal: the point is a positive multiple of the direction.
        let p = [(s.point[0] - 2010.0) / 20.0, (s.point[1] - 2010.0) / 20.0];
        let cross = p[0] * far[1] - p[1] * far[0];
        assert!(
            cross.abs() < 1e-2 * far[0].hypot(far[1]),
            "{p:?} not toward {far:?}"
        );
        let (i, j) = s.view_cell();
        let margin = [i, j, VIEW_SIZE - 1 - i, VIEW_SIZE - 1 - j]
            .into_iter()
            .min()
            .unwrap();
        assert_eq!(margin, 3, "three cells from the nearest edge");
    }
}

#[test]
fn at_the_margin() {
    let g = grid();
    // 25 cells is the view's edge: inside. 26 is outside: pulled in to 22.
    let edge = shadow_goal(g, V, at([25.0, 0.0]));
    assert!(!edge.shadowed);
    assert_eq!(edge.view_cell(), (VIEW_CENTRE, VIEW_SIZE - 1));
    let past = shadow_goal(g, V, at([26.0, 0.0]));
    assert!(past.shadowed);
    assert_eq!(past.offset, [22, 0]);
    assert_eq!(past.view_cell(), (VIEW_CENTRE, VIEW_SIZE - 4));
    let exactly = shadow_goal(g, V, at([-22.0, 22.0]));
    assert!(!exactly.shadowed);
    assert_eq!(exactly.view_cell(), (3, 3));
}

#[test]
fn a_hull_wider_than_the_view_marks_all_of_it() {
    // The radius was capped at 102 cells: a contact 200 cells east with a hull of 230 cells,
    // which covers the whole view, marked none of it.
    let g = grid();
    let mut o = Observation {
        position: at([0.0, 0.0]),
        ..Default::default()
    };
    o.contact_count = 1;
    o.contacts[0] = Contact {
        position: at([200.0, 0.0]),
        radius: 230.0 * 20.0,
        ..Default::default()
    };
    let mut bits = ViewBits::empty(ViewLayout::SNAPSHOT);
    build_view_bits(g, &o, at([5.0, 0.0]), ViewLayout::SNAPSHOT, &mut bits).unwrap();
    let marked = (0..VIEW_SIZE)
        .flat_map(|i| (0..VIEW_SIZE).map(move |j| (i, j)))
        .filter(|&(i, j)| bits.get(CHANNEL_OBSTACLES, i, j))
        .count();
    assert_eq!(marked, VIEW_SIZE * VIEW_SIZE);
}

#[test]
fn the_view_copies_the_map_and_marks_goal_and_contacts() {
    let g = grid();
    // Near the west land and the south edge, so all three cases of the land copy run.
    for (col, row) in [(100u32, 100u32), (60, 10), (52, 199), (3, 5), (199, 199)] {
        let (x, y) = g.cell_centre(Cell { col, row });
        let mut o = Observation {
            position: [x + 3.0, y - 4.0],
            ..Default::default()
        };
        o.contact_count = 2;
        o.contacts[0] = Contact {
            position: [x + 100.0, y],
            radius: 0.0,
            ..Default::default()
        };
        o.contacts[1] = Contact {
            position: [x, y - 200.0],
            radius: 30.0,
            ..Default::default()
        };
        let v1 = ViewLayout::SNAPSHOT;
        let mut v = vec![0.0f32; v1.len()];
        let s = build_local_view(g, &o, [x + 5000.0, y], v1, &mut v).unwrap();
        let mut bits = ViewBits::empty(v1);
        assert_eq!(
            build_view_bits(g, &o, [x + 5000.0, y], v1, &mut bits),
            Ok(s)
        );
        for c in 0..3 {
            for i in 0..VIEW_SIZE {
                for j in 0..VIEW_SIZE {
                    assert_eq!(bits.get(c, i, j), v[index(c, i, j)] == 1.0, "({c},{i},{j})");
                }
            }
        }
        for i in 0..VIEW_SIZE {
            for j in 0..VIEW_SIZE {
                let (c, r) = (col as i64 - 25 + j as i64, row as i64 + 25 - i as i64);
                let land = if g.is_land_cell(c, r) { 1.0 } else { 0.0 };
                assert_eq!(
                    v[index(CHANNEL_LAND, i, j)],
                    land,
                    "({col},{row}) view ({i},{j})"
                );
            }
        }
        let goals: Vec<usize> = (0..v1.len())
            .filter(|&k| k / 2601 == CHANNEL_GOAL && v[k] != 0.0)
            .collect();
        assert_eq!(
            goals,
            [index(CHANNEL_GOAL, s.view_cell().0, s.view_cell().1)]
        );
        assert_eq!(s.view_cell(), (VIEW_CENTRE, VIEW_CENTRE + 22));
        // A point contact marks its own cell; a 30 m hull marks a disc of radius 2 cells.
        assert_eq!(
            v[index(CHANNEL_OBSTACLES, VIEW_CENTRE, VIEW_CENTRE + 5)],
            1.0
        );
        assert_eq!(
            v[index(CHANNEL_OBSTACLES, VIEW_CENTRE + 10, VIEW_CENTRE)],
            1.0
        );
        assert_eq!(
            v[index(CHANNEL_OBSTACLES, VIEW_CENTRE + 12, VIEW_CENTRE)],
            1.0
        );
        assert_eq!(
            v[index(CHANNEL_OBSTACLES, VIEW_CENTRE + 13, VIEW_CENTRE)],
            0.0
        );
        let marked = (0..2601)
            .filter(|&k| v[CHANNEL_OBSTACLES * 2601 + k] != 0.0)
            .count();
        assert_eq!(
            marked,
            1 + 13,
            "1 cell + the 13 cell centres within 2 cells"
        );
    }
    let off = Observation {
        position: [-50.0, 10.0],
        ..Default::default()
    };
    let layout = ViewLayout::DEFAULT;
    let mut v = vec![0.0; layout.len()];
    assert!(build_local_view(g, &off, [0.0, 0.0], layout, &mut v).is_err());
    assert_eq!(
        build_local_view(g, &off, [0.0, 0.0], layout, &mut v[1..]),
        Err(ViewError::ShortBuffer {
            needed: layout.len(),
            got: layout.len() - 1
        })
    );
    let mut bits = ViewBits::empty(layout);
    assert_eq!(
        build_view_bits(g, &off, [0.0, 0.0], layout, &mut bits),
        Err(ViewError::OffMap)
    );
    assert_eq!(bits, ViewBits::empty(layout), "left unchanged on error");
}

#[test]
fn a_v2_view_is_the_v1_view_with_its_motion_channels_after() {
    let g = grid();
    let (x, y) = g.cell_centre(V);
    let mut o = Observation {
        position: [x, y],
        ..Default::default()
    };
    // 300 m north coming south at 2 m/s, and one crossing 200 m east going north at 4 m/s.
    o.contact_count = 2;
    o.contacts[0] = Contact {
        position: [x, y + 300.0],
        velocity: [0.0, -2.0],
        radius: 20.0,
        id: 1,
    };
    o.contacts[1] = Contact {
        position: [x + 200.0, y - 100.0],
        velocity: [0.0, 4.0],
        radius: 20.0,
        id: 2,
    };
    let goal = [x + 5000.0, y];
    let v1 = ViewLayout::SNAPSHOT;
    let mut base = vec![0.0f32; v1.len()];
    build_local_view(g, &o, goal, v1, &mut base).unwrap();
    for bits in 0..=ViewLayout::ALL_BITS {
        let layout = ViewLayout::from_bits(bits).unwrap();
        let mut v = vec![0.0f32; layout.len()];
        build_local_view(g, &o, goal, layout, &mut v).unwrap();
        assert_eq!(v[..v1.len()], base[..], "{}", layout.name());
        let mut view = ViewBits::empty(layout);
        build_view_bits(g, &o, goal, layout, &mut view).unwrap();
        assert_eq!(view.rows().len(), layout.channels());
        for (k, &value) in v.iter().enumerate() {
            let (c, i, j) = (k / VIEW_AREA, k % VIEW_AREA / VIEW_SIZE, k % VIEW_SIZE);
            assert_eq!(view.get(c, i, j), value == 1.0);
        }
        for m in layout.motions() {
            let c = layout.channel_of(m).unwrap();
            assert!(c >= BASE_CHANNELS);
            let on = |dx: i32, dy: i32| {
                let (i, j) = ((25 - dy) as usize, (25 + dx) as usize);
                v[index(c, i, j)] == 1.0
            };
            match m {
                // 20 s on: 260 m north (13 cells), and 180 m east, 20 m south.
                Motion::Next => assert!(on(0, 13) && on(10, -1) && !on(0, 15)),
                // Swept over 60 s: 300 → 180 m north, and from 100 m south to 140 m north.
                Motion::Swept => {
                    assert!(on(0, 15) && on(0, 9) && !on(0, 7));
                    assert!(on(10, -5) && on(10, 7) && !on(10, -7));
                }
                // Head-on they meet 214 m north; sailing south they never do.
                Motion::Zone => assert!(on(0, 10) && !on(0, 15) && !on(0, -10)),
            }
        }
    }
}
