//! The contact sensor: other vessels within range, nearest first, at most a fixed number.

use vnplv_interfaces::{Contact, MAX_CONTACTS};

use crate::traffic::{TrafficVessel, dist};

/// Fills `out` with the active vessels within `range_m` of `own`, nearest first (ties by id),
/// at most `max.min(MAX_CONTACTS)`; returns how many.
pub fn sense(
    own: [f32; 2],
    vessels: &[TrafficVessel],
    range_m: f32,
    max: usize,
    out: &mut [Contact; MAX_CONTACTS],
) -> usize {
    let mut seen: Vec<(f32, &TrafficVessel)> = vessels
        .iter()
        .filter(|v| v.active)
        .map(|v| (dist(own, v.position), v))
        .filter(|(d, _)| *d <= range_m)
        .collect();
    seen.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.id.cmp(&b.1.id)));
    let n = seen.len().min(max).min(MAX_CONTACTS);
    for (slot, (_, v)) in out.iter_mut().zip(&seen[..n]) {
        *slot = Contact {
            position: v.position,
            velocity: v.velocity,
            radius: v.radius,
            id: v.id,
        };
    }
    for slot in out.iter_mut().skip(n) {
        *slot = Contact::default();
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_first_within_range_and_capped() {
        let v = |id: u32, x: f32, active: bool| TrafficVessel {
            id,
            position: [x, 0.0],
            velocity: [0.0; 2],
            radius: 20.0,
            active,
        };
        let vessels = [
            v(1, 500.0, true),
            v(2, 100.0, true),
            v(3, 900.0, true),
            v(4, 50.0, false),
            v(5, 300.0, true),
        ];
        let mut out = [Contact::default(); MAX_CONTACTS];
        assert_eq!(sense([0.0; 2], &vessels, 750.0, 16, &mut out), 3);
        assert_eq!([out[0].id, out[1].id, out[2].id], [2, 5, 1]);
        assert_eq!(out[3], Contact::default());
        assert_eq!(sense([0.0; 2], &vessels, 750.0, 2, &mut out), 2);
    }
}
