//! Squared Euclidean distances in `f32`, and the rounding margin that keeps triangle-inequality
//! pruning exact.
//!
//! Every squared distance in the crate is the sequential sum `Σ_d (x_d − c_d)²` taken in
//! dimension order, so the scalar function and the vectorised one-to-many kernels give the same
//! bits (Rust never contracts `a * b + c` into a fused multiply-add on its own). Pruned searches
//! therefore return exactly what a brute-force `argmin` over [`dist2`] returns.

/// Squared distance between two `dim`-vectors, summed in dimension order.
#[inline]
pub(crate) fn dist2(a: &[f32], b: &[f32]) -> f32 {
    let mut sum = 0.0f32;
    for (&x, &y) in a.iter().zip(b) {
        let t = x - y;
        sum += t * t;
    }
    sum
}

/// Squared distance evaluated in `f64` (used for inertia, where sums of many terms matter).
#[inline]
pub(crate) fn dist2_f64(a: &[f32], b: &[f32]) -> f64 {
    let mut sum = 0.0f64;
    for (&x, &y) in a.iter().zip(b) {
        let t = f64::from(x) - f64::from(y);
        sum += t * t;
    }
    sum
}

/// Relative safety factor for bounds built from computed distances.
///
/// A computed `sqrt(dist2)` is within about `(dim / 2 + 2)` units in the last place of the exact
/// distance; bounds are inflated (upper) or deflated (lower) by this factor, which is several
/// times larger, so a pruning decision taken on bounds never disagrees with a comparison of the
/// computed squared distances.
pub(crate) fn margin(dim: usize) -> f32 {
    1.0 + 4.0 * (dim as f32 + 4.0) * f32::EPSILON
}

/// Transposes a row-major `rows × dim` block into `dim × rows` (dimension-major), the layout the
/// one-to-many kernel vectorises over.
pub(crate) fn transpose(values: &[f32], dim: usize) -> Vec<f32> {
    let rows = values.len() / dim;
    let mut out = vec![0.0; values.len()];
    for (r, row) in values.chunks_exact(dim).enumerate() {
        for (d, &v) in row.iter().enumerate() {
            out[d * rows + r] = v;
        }
    }
    out
}

/// Writes into `out[r]` the squared distance from `x` to row `r` of a dimension-major block
/// `transposed` of `out.len()` rows; bitwise equal to [`dist2`] on each row.
#[inline]
pub(crate) fn dist2_to_rows(x: &[f32], transposed: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, as checked on the line above.
            unsafe { dist2_to_rows_avx2(x, transposed, out) };
            return;
        }
    }
    dist2_to_rows_generic(x, transposed, out);
}

/// [`dist2_to_rows_generic`] compiled with AVX2 enabled (no FMA, so the bits do not change).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn dist2_to_rows_avx2(x: &[f32], transposed: &[f32], out: &mut [f32]) {
    dist2_to_rows_generic(x, transposed, out);
}

#[inline(always)]
fn dist2_to_rows_generic(x: &[f32], transposed: &[f32], out: &mut [f32]) {
    let rows = out.len();
    out.fill(0.0);
    for (&xd, column) in x.iter().zip(transposed.chunks_exact(rows)) {
        for (o, &c) in out.iter_mut().zip(column) {
            let t = xd - c;
            *o += t * t;
        }
    }
}

/// Index and value of the smallest entry, the lowest index winning ties (the brute-force rule
/// every search in the crate reproduces).
#[inline]
pub(crate) fn argmin(values: &[f32]) -> (usize, f32) {
    let mut best = 0;
    let mut best_value = f32::INFINITY;
    for (i, &v) in values.iter().enumerate() {
        if v < best_value {
            best = i;
            best_value = v;
        }
    }
    (best, best_value)
}

/// Sort key of a `(distance, index)` pair: by distance, then index. Distances are never
/// negative, so their bits order like their values, and one integer comparison (cheaper than
/// [`f32::total_cmp`] and a tie-break) orders the pair.
#[inline]
pub(crate) fn distance_key(&(d, j): &(f32, u32)) -> u64 {
    (u64::from(d.to_bits()) << 32) | u64::from(j)
}

/// Width of the tiles of [`nearest_two`].
const LANES: usize = 8;

/// Like [`transpose`], with the row count padded to a multiple of [`LANES`] by rows at
/// infinity (which are never nearest).
pub(crate) fn transpose_padded(values: &[f32], dim: usize) -> Vec<f32> {
    let rows = values.len() / dim;
    let padded = rows.div_ceil(LANES) * LANES;
    let mut out = vec![f32::INFINITY; padded * dim];
    for (r, row) in values.chunks_exact(dim).enumerate() {
        for (d, &v) in row.iter().enumerate() {
            out[d * padded + r] = v;
        }
    }
    out
}

/// Brute-force nearest row of a [`transpose_padded`] block: `(index, d², second smallest d²)`,
/// the lowest index winning ties; the squared distances are bitwise those of [`dist2`].
#[inline]
pub(crate) fn nearest_two(x: &[f32], padded: &[f32]) -> (usize, f32, f32) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, as checked on the line above.
            return unsafe { nearest_two_avx2(x, padded) };
        }
    }
    nearest_two_generic(x, padded)
}

/// [`nearest_two_generic`] compiled with AVX2 enabled (no FMA, so the bits do not change).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn nearest_two_avx2(x: &[f32], padded: &[f32]) -> (usize, f32, f32) {
    nearest_two_generic(x, padded)
}

#[inline(always)]
fn nearest_two_generic(x: &[f32], padded: &[f32]) -> (usize, f32, f32) {
    let rows = padded.len() / x.len();
    // Lane l tracks rows l, l + LANES, l + 2·LANES, …: indices increase within a lane, so a
    // strict comparison keeps the lowest index there.
    let mut best = [f32::INFINITY; LANES];
    let mut second = [f32::INFINITY; LANES];
    let mut index = [0usize; LANES];
    for tile in 0..rows / LANES {
        let mut acc = [0.0f32; LANES];
        for (d, &xd) in x.iter().enumerate() {
            let c = &padded[d * rows + tile * LANES..][..LANES];
            for (a, &c) in acc.iter_mut().zip(c) {
                let t = xd - c;
                *a += t * t;
            }
        }
        for (l, &v) in acc.iter().enumerate() {
            let better = v < best[l];
            second[l] = if better { best[l] } else { second[l].min(v) };
            index[l] = if better { tile * LANES + l } else { index[l] };
            best[l] = if better { v } else { best[l] };
        }
    }
    let mut win = 0;
    for l in 1..LANES {
        if best[l] < best[win] || (best[l] == best[win] && index[l] < index[win]) {
            win = l;
        }
    }
    let mut runner_up = second[win];
    for (l, &b) in best.iter().enumerate() {
        if l != win {
            runner_up = runner_up.min(b);
        }
    }
    (index[win], best[win], runner_up)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vectorised_kernel_matches_scalar_bits() {
        let dim = 11;
        let rows: Vec<f32> = (0..37 * dim)
            .map(|i| ((i * 7919) % 101) as f32 * 0.37)
            .collect();
        let x: Vec<f32> = (0..dim).map(|i| i as f32 * 1.3 - 2.0).collect();
        let mut out = vec![0.0; 37];
        dist2_to_rows(&x, &transpose(&rows, dim), &mut out);
        for (r, row) in rows.chunks_exact(dim).enumerate() {
            assert_eq!(out[r].to_bits(), dist2(&x, row).to_bits());
        }
    }

    #[test]
    fn nearest_two_matches_brute_force_with_ties() {
        let dim = 3;
        // 21 rows (not a multiple of the tile width), with exact duplicates of the nearest.
        let mut rows: Vec<f32> = (0..21 * dim).map(|i| ((i * 37) % 23) as f32).collect();
        rows.copy_within(5 * dim..6 * dim, 17 * dim);
        rows.copy_within(5 * dim..6 * dim, 2 * dim);
        let padded = transpose_padded(&rows, dim);
        for x in [
            [3.0f32, 12.0, 0.0],
            rows[5 * dim..6 * dim].try_into().unwrap(),
            [40.0, -3.0, 7.5],
        ] {
            let d2: Vec<f32> = rows.chunks_exact(dim).map(|r| dist2(&x, r)).collect();
            let (best, best_d2) = argmin(&d2);
            let mut sorted = d2.clone();
            sorted.sort_by(f32::total_cmp);
            let (i, v, second) = nearest_two(&x, &padded);
            assert_eq!(
                (i, v.to_bits(), second.to_bits()),
                (best, best_d2.to_bits(), sorted[1].to_bits())
            );
        }
    }

    #[test]
    fn argmin_prefers_lowest_index_on_ties() {
        assert_eq!(argmin(&[3.0, 1.0, 1.0, 2.0]), (1, 1.0));
    }
}
