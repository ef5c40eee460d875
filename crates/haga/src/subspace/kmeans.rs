//! k-means with k-means++ seeding and restarts (paper §2.2: the key poses of a motion).
//!
//! Hand-written rather than taken from linfa-clustering: linfa would bring ndarray 0.16 and a
//! second `rand` generation into a crate that otherwise uses nalgebra and rand 0.10, for some
//! 80 lines of Lloyd iterations. The points are clustered in lexicographic order, so the result
//! does not depend on the order of the frames (a walking cycle has many near-equal local optima,
//! and which one a seeded run finds would otherwise depend on it).
//! Deterministic for a given RNG state: k-means++ draws, then
//! Lloyd iterations until no label changes; the restart with the lowest inertia (sum of
//! squared distances to the assigned centre) wins, earlier restarts winning ties.

use super::SubspaceError;
use rand::{Rng, RngExt};

/// Parameters of [`KMeansParams::fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KMeansParams {
    /// Number of clusters (the paper: 4).
    pub k: usize,
    /// Independent k-means++ starts; the best is kept.
    pub restarts: usize,
    /// Cap on Lloyd iterations per start.
    pub max_iter: usize,
}

impl Default for KMeansParams {
    fn default() -> Self {
        Self {
            k: 4,
            restarts: 50,
            max_iter: 300,
        }
    }
}

/// A fitted clustering.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeans {
    /// Cluster centres.
    pub centres: Vec<Vec<f64>>,
    /// The cluster of each point.
    pub labels: Vec<usize>,
    /// Sum of squared distances of the points to their centres.
    pub inertia: f64,
}

/// Squared Euclidean distance of two vectors of the same length.
pub(crate) fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

fn nearest(p: &[f64], centres: &[Vec<f64>]) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    for (j, c) in centres.iter().enumerate() {
        let d = dist2(p, c);
        if d < best.1 {
            best = (j, d);
        }
    }
    best
}

impl KMeansParams {
    /// Checks the parameters against the number of points.
    pub fn check(&self, points: usize) -> Result<(), SubspaceError> {
        if self.k == 0 {
            return Err(SubspaceError::InvalidParameter(
                "the number of clusters must be at least 1".into(),
            ));
        }
        if self.k > points {
            return Err(SubspaceError::InvalidParameter(format!(
                "{} clusters requested but only {points} frames",
                self.k
            )));
        }
        if self.restarts == 0 || self.max_iter == 0 {
            return Err(SubspaceError::InvalidParameter(
                "k-means needs at least one restart and one iteration".into(),
            ));
        }
        Ok(())
    }

    /// Clusters `points` (all of one dimension).
    pub fn fit<R: Rng + ?Sized>(
        &self,
        points: &[Vec<f64>],
        rng: &mut R,
    ) -> Result<KMeans, SubspaceError> {
        self.check(points.len())?;
        // Cluster the points in a canonical (lexicographic) order, so that the result depends
        // on the set of points and the seed only, never on the order the frames came in.
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| {
            points[a]
                .iter()
                .zip(&points[b])
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let sorted: Vec<Vec<f64>> = order.iter().map(|&i| points[i].clone()).collect();
        let mut best: Option<KMeans> = None;
        for _ in 0..self.restarts {
            let run = self.lloyd(&sorted, self.seed_plus_plus(&sorted, rng));
            if best.as_ref().is_none_or(|b| run.inertia < b.inertia) {
                best = Some(run);
            }
        }
        let mut best =
            best.ok_or_else(|| SubspaceError::InvalidParameter("no k-means restart ran".into()))?;
        let mut labels = vec![0; points.len()];
        for (k, &i) in order.iter().enumerate() {
            labels[i] = best.labels[k];
        }
        best.labels = labels;
        Ok(best)
    }

    /// k-means++ seeding: the first centre uniformly, each next one with probability
    /// proportional to the squared distance to the nearest chosen centre.
    fn seed_plus_plus<R: Rng + ?Sized>(&self, points: &[Vec<f64>], rng: &mut R) -> Vec<Vec<f64>> {
        let mut centres = vec![points[rng.random_range(0..points.len())].clone()];
        let mut d2: Vec<f64> = points.iter().map(|p| dist2(p, &centres[0])).collect();
        while centres.len() < self.k {
            let total: f64 = d2.iter().sum();
            let pick = if total > 0.0 {
                let mut r = rng.random::<f64>() * total;
                let mut pick = points.len() - 1;
                for (i, &d) in d2.iter().enumerate() {
                    if r < d {
                        pick = i;
                        break;
                    }
                    r -= d;
                }
                pick
            } else {
                rng.random_range(0..points.len())
            };
            centres.push(points[pick].clone());
            for (d, p) in d2.iter_mut().zip(points) {
                *d = d.min(dist2(p, &centres[centres.len() - 1]));
            }
        }
        centres
    }

    fn lloyd(&self, points: &[Vec<f64>], mut centres: Vec<Vec<f64>>) -> KMeans {
        let dim = points[0].len();
        let mut labels = vec![usize::MAX; points.len()];
        for _ in 0..self.max_iter {
            let mut changed = false;
            for (l, p) in labels.iter_mut().zip(points) {
                let (j, _) = nearest(p, &centres);
                if *l != j {
                    *l = j;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
            let mut sums = vec![vec![0.0; dim]; self.k];
            let mut counts = vec![0usize; self.k];
            for (&l, p) in labels.iter().zip(points) {
                counts[l] += 1;
                for (s, v) in sums[l].iter_mut().zip(p) {
                    *s += v;
                }
            }
            for j in 0..self.k {
                if counts[j] > 0 {
                    centres[j] = sums[j].iter().map(|s| s / counts[j] as f64).collect();
                } else {
                    // An empty cluster takes the point farthest from its own centre.
                    let far = (0..points.len())
                        .max_by(|&a, &b| {
                            dist2(&points[a], &centres[labels[a]])
                                .total_cmp(&dist2(&points[b], &centres[labels[b]]))
                        })
                        .unwrap_or(0);
                    centres[j] = points[far].clone();
                    labels[far] = j;
                }
            }
        }
        let inertia = points
            .iter()
            .zip(&labels)
            .map(|(p, &l)| dist2(p, &centres[l]))
            .sum();
        KMeans {
            centres,
            labels,
            inertia,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn blobs() -> Vec<Vec<f64>> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut v = Vec::new();
        for c in [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]] {
            for _ in 0..30 {
                v.push(vec![
                    c[0] + rng.random::<f64>() - 0.5,
                    c[1] + rng.random::<f64>() - 0.5,
                ]);
            }
        }
        v
    }

    #[test]
    fn finds_three_separated_blobs() {
        let pts = blobs();
        let p = KMeansParams {
            k: 3,
            ..Default::default()
        };
        let km = p
            .fit(&pts, &mut Xoshiro256PlusPlus::seed_from_u64(7))
            .unwrap();
        for b in 0..3 {
            let l = km.labels[b * 30];
            assert!(km.labels[b * 30..(b + 1) * 30].iter().all(|&x| x == l));
        }
        assert!(km.inertia < 90.0 * 0.5);
    }

    #[test]
    fn same_seed_same_result() {
        let pts = blobs();
        let p = KMeansParams::default();
        let a = p
            .fit(&pts, &mut Xoshiro256PlusPlus::seed_from_u64(3))
            .unwrap();
        let b = p
            .fit(&pts, &mut Xoshiro256PlusPlus::seed_from_u64(3))
            .unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn rejects_bad_k() {
        let pts = blobs();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
        for k in [0, 91] {
            let p = KMeansParams {
                k,
                ..Default::default()
            };
            assert!(matches!(
                p.fit(&pts, &mut rng),
                Err(SubspaceError::InvalidParameter(_))
            ));
        }
    }
}
