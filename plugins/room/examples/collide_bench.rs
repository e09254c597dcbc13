//! Timing of the collision queries the editor's drag runs every frame.
//!
//! `cargo run --release -p room --example collide_bench` prints, per query, the median time per
//! call over 101 rounds of a batch of varied inputs, with the 10th and 90th percentiles as the
//! spread, and what the inputs were like (how many pairs overlapped, how many resolved).

use std::error::Error;
use std::f32::consts::TAU;
use std::hint::black_box;
use std::time::Instant;

use glam::{Quat, Vec2, Vec3};
use room::Layout;
use room::collide::{Collider, ConvexHull, Obb, PosedHull, RoomCollider};

/// Rounds per query: an odd count, so the median is one of them.
const ROUNDS: usize = 101;

/// A small deterministic generator (64-bit LCG, Knuth's MMIX constants), so runs compare.
struct Lcg(u64);

impl Lcg {
    fn next_f32(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }

    fn vec3(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }

    fn rotation(&mut self) -> Quat {
        Quat::from_rotation_y(self.range(0.0, TAU))
            * Quat::from_rotation_x(self.range(-0.5, 0.5))
            * Quat::from_rotation_z(self.range(-0.5, 0.5))
    }
}

/// Median, 10th and 90th percentile of `f` over [`ROUNDS`] rounds, ns per call; each round
/// calls `f(i)` for every `i` in `0..batch`.
fn time(batch: usize, mut f: impl FnMut(usize)) -> (f64, f64, f64) {
    let mut per_call: Vec<f64> = (0..ROUNDS)
        .map(|_| {
            let start = Instant::now();
            for i in 0..batch {
                f(i);
            }
            start.elapsed().as_nanos() as f64 / batch as f64
        })
        .collect();
    per_call.sort_by(f64::total_cmp);
    (
        per_call[ROUNDS / 2],
        per_call[ROUNDS / 10],
        per_call[ROUNDS * 9 / 10],
    )
}

fn row(name: &str, (median, p10, p90): (f64, f64, f64), note: &str) {
    println!("| {name:<34} | {median:>9.0} | {p10:>7.0} – {p90:<7.0} | {note} |");
}

fn l_room() -> Layout {
    Layout {
        floor_y: 0.0,
        ceiling_y: 2.6,
        walls: [
            (0.0, 0.0),
            (6.0, 0.0),
            (6.0, 3.0),
            (3.0, 3.0),
            (3.0, 6.0),
            (0.0, 6.0),
        ]
        .into_iter()
        .map(|(x, z)| Vec2::new(x, z))
        .collect(),
        openings: Vec::new(),
        manhattan: true,
        guessed_walls: Vec::new(),
    }
}

/// An irregular blob: `n` random points on an ellipsoid of half axes `half`.
fn blob(rng: &mut Lcg, n: usize, half: Vec3) -> Vec<Vec3> {
    (0..n)
        .map(|_| {
            let d = rng.vec3(-1.0, 1.0).normalize_or_zero();
            d * half
        })
        .collect()
}

#[expect(
    clippy::too_many_lines,
    reason = "a benchmark script: each case run, timed and printed in the order of the README's table"
)]
fn main() -> Result<(), Box<dyn Error>> {
    let mut rng = Lcg(0x5eed);
    const PAIRS: usize = 1024;

    println!("| query                              | median ns | p10 – p90 ns      | inputs |");
    println!("|------------------------------------|-----------|-------------------|--------|");

    // Box–box: random boxes within 1 m of each other, about half overlapping.
    let boxes: Vec<(Obb, Obb)> = (0..PAIRS)
        .map(|_| {
            let a = Obb::new(Vec3::ZERO, rng.rotation(), rng.vec3(0.2, 0.6))?;
            let b = Obb::new(rng.vec3(-1.0, 1.0), rng.rotation(), rng.vec3(0.2, 0.6))?;
            Ok((a, b))
        })
        .collect::<Result<_, room::collide::CollideError>>()?;
    let box_colliders: Vec<(Collider, Collider)> = boxes
        .iter()
        .map(|(a, b)| (Collider::Box(*a), Collider::Box(*b)))
        .collect();
    let overlapping = box_colliders
        .iter()
        .filter(|(a, b)| a.penetration(b).is_some())
        .count();
    row(
        "OBB–OBB penetration (15 axes)",
        time(PAIRS, |i| {
            let (a, b) = &box_colliders[i];
            black_box(black_box(a).penetration(black_box(b)));
        }),
        &format!("{overlapping}/{PAIRS} pairs overlap"),
    );

    // Hull–hull: 32-vertex hulls of irregular blobs.
    let locals: Vec<ConvexHull> = (0..16)
        .map(|_| {
            let half = rng.vec3(0.2, 0.6);
            ConvexHull::from_points_capped(&blob(&mut rng, 400, half), 32)
        })
        .collect::<Result<_, _>>()?;
    let vertices: usize = locals.iter().map(|h| h.vertices().len()).sum();
    let planes: usize = locals.iter().map(|h| h.planes().len()).sum();
    let edges: usize = locals.iter().map(|h| h.edge_count()).sum();
    let hulls: Vec<(Collider, Collider)> = (0..PAIRS)
        .map(|i| {
            let a = PosedHull::new(&locals[i % 16], Vec3::ZERO, rng.rotation(), Vec3::ONE)?;
            let b = PosedHull::new(
                &locals[(i * 7 + 3) % 16],
                rng.vec3(-0.9, 0.9),
                rng.rotation(),
                Vec3::ONE,
            )?;
            Ok((Collider::Hull(a), Collider::Hull(b)))
        })
        .collect::<Result<_, room::collide::CollideError>>()?;
    let overlapping = hulls
        .iter()
        .filter(|(a, b)| a.penetration(b).is_some())
        .count();
    row(
        "hull–hull penetration (32 vertices)",
        time(PAIRS, |i| {
            let (a, b) = &hulls[i];
            black_box(black_box(a).penetration(black_box(b)));
        }),
        &format!(
            "{overlapping}/{PAIRS} overlap; mean {:.0} vertices, {:.0} planes, {:.0} edges",
            vertices as f64 / 16.0,
            planes as f64 / 16.0,
            edges as f64 / 16.0
        ),
    );
    row(
        "hull–OBB penetration",
        time(PAIRS, |i| {
            let (a, _) = &hulls[i];
            let (_, b) = &box_colliders[i];
            black_box(black_box(a).penetration(black_box(b)));
        }),
        "same hulls against the boxes above",
    );
    row(
        "PosedHull::set_pose (32 vertices)",
        {
            let mut posed = PosedHull::new(&locals[0], Vec3::ZERO, Quat::IDENTITY, Vec3::ONE)?;
            time(PAIRS, |i| {
                let t = Vec3::splat(i as f32 * 1e-3);
                black_box(posed.set_pose(
                    &locals[i % 16],
                    t,
                    Quat::from_rotation_y(0.3),
                    Vec3::ONE,
                ))
                .ok();
            })
        },
        "re-posing into reused buffers",
    );

    // The room: an L of 6 × 6 m with a 3 × 3 m bite, furnished with 50 pieces that stand
    // inside it and clear of each other (placed by rejection).
    let layout = l_room();
    let room = RoomCollider::new(&layout)?;
    let mut others: Vec<Collider> = Vec::new();
    while others.len() < 50 {
        let half = rng.vec3(0.15, 0.3);
        let candidate = Collider::Box(Obb::new(
            Vec3::new(rng.range(0.0, 6.0), half.y, rng.range(0.0, 6.0)),
            Quat::from_rotation_y(rng.range(0.0, TAU)),
            half,
        )?);
        let placed = candidate.translated(room.resolve_room(&candidate)?.translation);
        if others.iter().all(|o| placed.penetration(o).is_none()) {
            others.push(placed);
        }
    }
    // Pieces dragged anywhere over the room's bounding box, some through walls and others.
    let pieces: Vec<Collider> = (0..256)
        .map(|_| {
            let half = rng.vec3(0.2, 0.5);
            Obb::new(
                Vec3::new(
                    rng.range(-0.5, 6.5),
                    half.y + rng.range(-0.1, 0.1),
                    rng.range(-0.5, 6.5),
                ),
                Quat::from_rotation_y(rng.range(0.0, TAU)),
                half,
            )
            .map(Collider::Box)
        })
        .collect::<Result<_, _>>()?;
    let mut resolved = 0;
    let mut touched = 0;
    for p in &pieces {
        let r = room.resolve(p, &others)?;
        resolved += usize::from(r.resolved);
        touched += usize::from(r.translation != Vec3::ZERO);
    }
    row(
        "resolve: L room + 50 pieces",
        time(pieces.len(), |i| {
            black_box(room.resolve(black_box(&pieces[i]), black_box(&others))).ok();
        }),
        &format!(
            "{touched}/{} needed a push, {resolved}/{} resolved",
            pieces.len(),
            pieces.len()
        ),
    );
    row(
        "resolve_room: L room only",
        time(pieces.len(), |i| {
            black_box(room.resolve_room(black_box(&pieces[i]))).ok();
        }),
        "same pieces",
    );
    let hull_pieces: Vec<Collider> = (0..256)
        .map(|i| {
            PosedHull::new(
                &locals[i % 16],
                Vec3::new(rng.range(-0.5, 6.5), 0.5, rng.range(-0.5, 6.5)),
                Quat::from_rotation_y(rng.range(0.0, TAU)),
                Vec3::ONE,
            )
            .map(Collider::Hull)
        })
        .collect::<Result<_, _>>()?;
    row(
        "resolve: 32-vertex hull, L + 50",
        time(hull_pieces.len(), |i| {
            black_box(room.resolve(black_box(&hull_pieces[i]), black_box(&others))).ok();
        }),
        "hull pieces over the same room",
    );
    let mut snapped = 0;
    for p in &pieces {
        snapped += usize::from(room.snap_to_wall(p, 0.5)?.is_some());
    }
    row(
        "snap_to_wall (0.5 m reach)",
        time(pieces.len(), |i| {
            black_box(room.snap_to_wall(black_box(&pieces[i]), 0.5)).ok();
        }),
        &format!("{snapped}/{} within reach", pieces.len()),
    );
    row(
        "snap_to_floor",
        time(pieces.len(), |i| {
            black_box(room.snap_to_floor(black_box(&pieces[i]))).ok();
        }),
        "",
    );

    // One-off cost: building a hull from a mesh-sized point set.
    let mesh = blob(&mut rng, 20_000, Vec3::new(0.5, 0.4, 0.9));
    let start = Instant::now();
    let hull = ConvexHull::from_points(&mesh)?;
    println!(
        "\nConvexHull::from_points on 20 000 points: {:.2} ms, {} vertices, {} planes, \
         approximation error {:.1} mm (blob half axes 0.5, 0.4, 0.9 m)",
        start.elapsed().as_secs_f64() * 1e3,
        hull.vertices().len(),
        hull.planes().len(),
        hull.approximation_error_m() * 1e3
    );
    Ok(())
}
