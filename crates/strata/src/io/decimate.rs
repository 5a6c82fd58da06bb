//! Long series drawn from their min/max envelope: a figure of a run of millions of samples
//! keeps its size and drawing time bounded (a few thousand points per line, still several per
//! pixel of the 900-pixel-wide figures) and shows every extreme. Shorter series are drawn as
//! they are. Hand-written: a few lines that no plotting crate offers for plotters' series.

/// Most points drawn per line; a longer line is reduced to its envelope.
pub const MAX_POINTS_PER_LINE: usize = 8192;

/// `points` (in time order) when there are at most [`MAX_POINTS_PER_LINE`], otherwise, for
/// consecutive buckets of points, the smallest and the largest value of each bucket in their
/// time order (the first and last points are kept).
pub(crate) fn envelope(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let n = points.len();
    if n <= MAX_POINTS_PER_LINE {
        return points;
    }
    // Two points per bucket, and the two ends.
    let buckets = (MAX_POINTS_PER_LINE - 2) / 2;
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(MAX_POINTS_PER_LINE);
    out.push(points[0]);
    for bucket in points[1..n - 1].chunks(size) {
        let (mut low, mut high) = (0, 0);
        for (i, p) in bucket.iter().enumerate() {
            if p.1 < bucket[low].1 {
                low = i;
            }
            if p.1 > bucket[high].1 {
                high = i;
            }
        }
        let (first, second) = if low <= high {
            (low, high)
        } else {
            (high, low)
        };
        out.push(bucket[first]);
        if second != first {
            out.push(bucket[second]);
        }
    }
    out.push(points[n - 1]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_lines_are_unchanged_and_long_ones_keep_their_extremes_in_order() {
        let short: Vec<(f64, f64)> = (0..100).map(|k| (k as f64, (k % 7) as f64)).collect();
        assert_eq!(envelope(short.clone()), short);
        let n = 1_000_003;
        let long: Vec<(f64, f64)> = (0..n)
            .map(|k| {
                let t = k as f64;
                let spike = if k == 777_777 {
                    50.0
                } else if k == 123_456 {
                    -50.0
                } else {
                    0.0
                };
                (t, (t * 0.001).sin() + spike)
            })
            .collect();
        let reduced = envelope(long.clone());
        assert!(reduced.len() <= MAX_POINTS_PER_LINE, "{}", reduced.len());
        assert_eq!(reduced.first(), long.first());
        assert_eq!(reduced.last(), long.last());
        assert!(reduced.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        assert!(reduced.contains(&long[777_777]));
        assert!(reduced.contains(&long[123_456]));
    }
}
