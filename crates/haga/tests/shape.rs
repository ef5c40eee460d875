//! Shape contexts, χ² costs and observations: invariances, exactness of the fast paths,
//! typed errors, and the fitness landscape on real data.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use haga::shape::context::{Descriptors, ShapeContextParams};
use haga::shape::cost::{
    CostKind, chi2, chi2_fast, cost_matrix, matching_cost, matching_cost_within,
};
use haga::shape::{Observation, ObserveParams, ShapeError};
use image::{GrayImage, Luma};
use proptest::prelude::*;

fn blob(seed: f64) -> Vec<[f64; 2]> {
    (0..100)
        .map(|i| {
            let t = i as f64 / 100.0 * std::f64::consts::TAU;
            let r = 1.0 + 0.3 * (3.0 * t + seed).sin() + 0.1 * (7.0 * t).cos();
            [r * t.cos() * 40.0 + 100.0, r * t.sin() * 70.0 + 80.0]
        })
        .collect()
}

fn describe(p: &[[f64; 2]]) -> Descriptors {
    let mut d = Descriptors::default();
    ShapeContextParams::default().compute(p, &mut d).unwrap();
    d
}

#[test]
fn identical_sets_cost_zero() {
    let d = describe(&blob(0.0));
    for kind in [CostKind::Paper, CostKind::Symmetric, CostKind::Assignment] {
        // Zero up to single-precision rounding: the pruned Eq. (3) sums, per query point,
        // `H + G − 4 Σ q c / (q + c)` (totals near 2), clamped at 0 (see `shape::cost`).
        let c = matching_cost(&d, &d, kind);
        assert!((0.0..1e-5).contains(&c), "{kind:?}: {c}");
    }
    assert!(matching_cost(&d, &describe(&blob(1.0)), CostKind::Paper) > 1.0);
}

#[test]
fn cost_is_invariant_to_translation_and_uniform_scale() {
    let a = blob(0.0);
    let b = blob(0.7);
    let base = matching_cost(&describe(&a), &describe(&b), CostKind::Paper);
    for (s, tx, ty) in [(1.0, 13.0, -7.5), (2.5, 0.0, 0.0), (0.37, -40.0, 99.0)] {
        let t: Vec<[f64; 2]> = b.iter().map(|p| [s * p[0] + tx, s * p[1] + ty]).collect();
        let c = matching_cost(&describe(&a), &describe(&t), CostKind::Paper);
        assert!((c - base).abs() < 1e-5, "scale {s}: {c} vs {base}");
    }
}

#[test]
fn fast_chi2_and_pruned_cost_equal_the_plain_formula() {
    let qa = describe(&blob(0.0));
    let qb = describe(&blob(2.0));
    for i in 0..100 {
        for j in (0..100).step_by(7) {
            let (g, h) = (qa.row(i), qb.row(j));
            assert!((f64::from(chi2_fast(g, h)) - chi2(g, h)).abs() < 1e-6);
        }
    }
    // Pruned Eq. (3) = brute-force row minima.
    let m = cost_matrix(&qa, &qb);
    let brute: f64 = (0..100)
        .map(|j| {
            (0..100)
                .map(|u| m[j * 100 + u])
                .fold(f64::INFINITY, f64::min)
        })
        .sum();
    let fast = matching_cost(&qa, &qb, CostKind::Paper);
    assert!((fast - brute).abs() < 1e-4, "{fast} vs {brute}");
    // Assignment ≥ the paper's cost (each row's minimum is a lower bound).
    assert!(matching_cost(&qa, &qb, CostKind::Assignment) >= fast - 1e-6);
}

proptest! {
    /// The pruned Eq. (3) equals the brute-force row minima for any set sizes (including the
    /// tiny ones, whose single group of 8 candidates is partly empty) and any shapes.
    #[test]
    fn pruned_cost_equals_brute_force(
        q in proptest::collection::vec((0.0f64..100.0, 0.0f64..100.0), 2..60),
        c in proptest::collection::vec((0.0f64..100.0, 0.0f64..100.0), 2..60),
    ) {
        let q: Vec<[f64; 2]> = q.into_iter().map(|(x, y)| [x, y]).collect();
        let c: Vec<[f64; 2]> = c.into_iter().map(|(x, y)| [x, y]).collect();
        let (dq, dc) = (describe(&q), describe(&c));
        let m = cost_matrix(&dq, &dc);
        let brute: f64 = (0..dq.len)
            .map(|j| (0..dc.len).map(|u| m[j * dc.len + u]).fold(f64::INFINITY, f64::min))
            .sum();
        let fast = matching_cost(&dq, &dc, CostKind::Paper);
        prop_assert!((fast - brute).abs() < 1e-4 * (1.0 + brute), "{} vs {}", fast, brute);
    }

    /// Stopping early: a cost at or below the limit is bit-identical to the full cost; above
    /// it the result is above the limit and no more than the cost.
    #[test]
    fn bounded_cost_is_exact_below_the_limit(
        q in proptest::collection::vec((0.0f64..100.0, 0.0f64..100.0), 2..60),
        c in proptest::collection::vec((0.0f64..100.0, 0.0f64..100.0), 2..60),
        frac in 0.0f64..1.5,
        kind in 0usize..3,
    ) {
        let q: Vec<[f64; 2]> = q.into_iter().map(|(x, y)| [x, y]).collect();
        let c: Vec<[f64; 2]> = c.into_iter().map(|(x, y)| [x, y]).collect();
        let (dq, dc) = (describe(&q), describe(&c));
        let kind = [CostKind::Paper, CostKind::Symmetric, CostKind::Assignment][kind];
        let full = matching_cost(&dq, &dc, kind);
        let limit = frac * full;
        let b = matching_cost_within(&dq, &dc, kind, limit);
        if full <= limit {
            prop_assert_eq!(b.to_bits(), full.to_bits());
        } else {
            prop_assert!(b > limit && b <= full + 1e-9, "{} vs limit {} cost {}", b, limit, full);
        }
        prop_assert_eq!(matching_cost_within(&dq, &dc, kind, full).to_bits(), full.to_bits());
    }

    #[test]
    fn chi2_is_symmetric_and_non_negative(
        a in proptest::collection::vec(0.0f32..1.0, 64),
        b in proptest::collection::vec(0.0f32..1.0, 64),
    ) {
        let (sa, sb): (f32, f32) = (a.iter().sum(), b.iter().sum());
        let g: Vec<f32> = a.iter().map(|v| v / sa.max(1e-6)).collect();
        let h: Vec<f32> = b.iter().map(|v| v / sb.max(1e-6)).collect();
        let x = chi2(&g, &h);
        prop_assert!(x >= 0.0);
        prop_assert!((x - chi2(&h, &g)).abs() < 1e-9);
        prop_assert!((f64::from(chi2_fast(&g, &h)) - x).abs() < 1e-5);
        prop_assert!(chi2(&g, &g).abs() < 1e-12);
    }

    #[test]
    fn shape_contexts_ignore_translation_and_scale(
        s in 0.1f64..10.0, tx in -500.0f64..500.0, ty in -500.0f64..500.0, seed in 0.0f64..6.0
    ) {
        let a = blob(seed);
        let t: Vec<[f64; 2]> = a.iter().map(|p| [s * p[0] + tx, s * p[1] + ty]).collect();
        let (da, dt) = (describe(&a), describe(&t));
        let diff = da.data.iter().zip(&dt.data).filter(|(x, y)| (*x - *y).abs() > 1e-6).count();
        // A pair within rounding of a bin border may flip bins under the transform; each flip
        // changes at most 4 entries. Allow 4 flips of the 9,900 ordered pairs.
        prop_assert!(diff <= 16, "{diff} bins differ");
    }
}

fn disc_mask(w: u32, h: u32, discs: &[(f64, f64, f64)], holes: &[(f64, f64, f64)]) -> GrayImage {
    GrayImage::from_fn(w, h, |x, y| {
        let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        let inside = |c: &(f64, f64, f64)| (px - c.0).powi(2) + (py - c.1).powi(2) <= c.2 * c.2;
        Luma([if discs.iter().any(inside) && !holes.iter().any(inside) {
            255
        } else {
            0
        }])
    })
}

#[test]
fn observation_keeps_the_largest_component_and_its_holes() {
    let m = disc_mask(
        200,
        200,
        &[(100.0, 100.0, 60.0), (20.0, 20.0, 8.0), (180.0, 20.0, 5.0)],
        &[(100.0, 100.0, 25.0)],
    );
    let o = Observation::from_mask(&m, &ObserveParams::default()).unwrap();
    assert_eq!(o.dropped_components, 2);
    assert_eq!(o.points.len(), 100);
    // Outer + hole circumference ≈ 2π(60 + 25) (digital contours run a little short).
    let want = std::f64::consts::TAU * 85.0;
    assert!(
        (o.boundary_length - want).abs() < 0.12 * want,
        "{} vs {want}",
        o.boundary_length
    );
    // Some samples lie on the hole.
    let near_hole = o
        .points
        .iter()
        .filter(|p| ((p[0] - 100.0).hypot(p[1] - 100.0) - 25.0).abs() < 3.0)
        .count();
    assert!(
        (20..=40).contains(&near_hole),
        "{near_hole} points on the hole"
    );
}

#[test]
fn a_silhouette_reaching_the_image_edge_is_flagged() {
    let p = ObserveParams::default();
    let inside = |discs: &[(f64, f64, f64)]| {
        Observation::from_mask(&disc_mask(120, 80, discs, &[]), &p)
            .unwrap()
            .touches_border
    };
    // One pixel of background all round: inside.
    assert!(!inside(&[(60.0, 40.0, 38.9)]));
    // Cut off by each of the four edges.
    for c in [(5.0, 40.0), (115.0, 40.0), (60.0, 3.0), (60.0, 77.0)] {
        assert!(inside(&[(c.0, c.1, 10.0)]), "{c:?}");
    }
    // Only the kept (largest) component counts.
    assert!(!inside(&[(60.0, 40.0, 20.0), (2.0, 2.0, 3.0)]));
}

/// The observation's points computed on the whole image, without the bounding-box crop
/// `Observation::from_mask` uses: threshold, largest component, border following, pixel
/// centres, even resampling.
fn whole_image_points(mask: &GrayImage, p: &ObserveParams) -> (Vec<[f64; 2]>, usize, usize) {
    let binary = GrayImage::from_fn(mask.width(), mask.height(), |x, y| {
        Luma([if mask.get_pixel(x, y).0[0] > p.threshold {
            255
        } else {
            0
        }])
    });
    let (kept, area, dropped) = haga::segment::largest_component(&binary);
    let mut segments = Vec::new();
    for c in imageproc::contours::find_contours::<i32>(&kept) {
        let n = c.points.len();
        for k in 0..n {
            let (a, b) = (c.points[k], c.points[(k + 1) % n]);
            let f = |v: i32| v as f32 + 0.5;
            segments.push([f(a.x), f(a.y), f(b.x), f(b.y)]);
        }
    }
    let mut points = Vec::new();
    haga::render::outline::resample_segments(&segments, p.points, &mut points);
    (points, area, dropped)
}

#[test]
fn the_bounding_box_crop_changes_no_observation() {
    let p = ObserveParams::default();
    let masks = [
        // Cut off by the left and top edges, with a hole and a speckle.
        disc_mask(
            120,
            100,
            &[(10.0, 20.0, 40.0), (100.0, 90.0, 3.0)],
            &[(25.0, 30.0, 8.0)],
        ),
        // Cut off by the right and bottom edges.
        disc_mask(120, 100, &[(110.0, 90.0, 30.0), (15.0, 15.0, 4.0)], &[]),
        // One pixel of background between the shape and each edge.
        disc_mask(61, 61, &[(30.5, 30.5, 29.5)], &[(30.5, 30.5, 6.0)]),
        // A flat top and a flat left side, well inside the image.
        GrayImage::from_fn(100, 90, |x, y| {
            Luma([
                if (20..80).contains(&x) && (15..70).contains(&y) && x + y < 130 {
                    255
                } else {
                    0
                },
            ])
        }),
        // Well inside, two equal speckles far apart.
        disc_mask(
            200,
            150,
            &[(90.0, 70.0, 35.0), (10.0, 140.0, 2.0), (190.0, 10.0, 2.0)],
            &[],
        ),
    ];
    for (k, m) in masks.iter().enumerate() {
        let o = Observation::from_mask(m, &p).unwrap();
        let (points, area, dropped) = whole_image_points(m, &p);
        assert_eq!(o.points, points, "mask {k}");
        assert_eq!((o.area, o.dropped_components), (area, dropped), "mask {k}");
        // The kept mask has the image's size and holds the kept component only.
        assert_eq!(o.mask.dimensions(), m.dimensions());
        assert_eq!(
            o.mask.pixels().filter(|v| v.0[0] > 0).count(),
            area,
            "mask {k}"
        );
    }
}

#[test]
fn empty_and_full_masks_are_typed_errors() {
    let p = ObserveParams::default();
    let empty = GrayImage::new(50, 40);
    assert!(matches!(
        Observation::from_mask(&empty, &p),
        Err(ShapeError::EmptyMask(127))
    ));
    let full = GrayImage::from_pixel(50, 40, Luma([255]));
    assert!(matches!(
        Observation::from_mask(&full, &p),
        Err(ShapeError::FullMask)
    ));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.png");
    std::fs::write(&bad, b"not a png").unwrap();
    let e = Observation::from_file(&bad, &p).unwrap_err();
    assert!(e.to_string().contains("bad.png"), "{e}");
    // RGB and JPEG inputs are read through luma.
    let m = disc_mask(60, 60, &[(30.0, 30.0, 20.0)], &[]);
    let rgb = image::DynamicImage::ImageLuma8(m).to_rgb8();
    let path = dir.path().join("rgb.png");
    rgb.save(&path).unwrap();
    assert!(Observation::from_file(&path, &p).is_ok());
}

/// A case proptest once found where single-precision binning in the set's own units moved
/// pairs across bin borders (29 bins differed).
#[test]
fn shape_contexts_ignore_a_large_offset_and_scale() {
    let a = blob(2.637042616910128);
    let (s, ty) = (3.516415073522984, 129.1131647973317);
    let t: Vec<[f64; 2]> = a.iter().map(|p| [s * p[0], s * p[1] + ty]).collect();
    let (da, dt) = (describe(&a), describe(&t));
    let diff = da
        .data
        .iter()
        .zip(&dt.data)
        .filter(|(x, y)| (*x - *y).abs() > 1e-6)
        .count();
    assert_eq!(diff, 0, "{diff} bins differ");
}
