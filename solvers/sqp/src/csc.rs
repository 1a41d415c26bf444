//! Compressed sparse columns from coordinates, in linear time.
//!
//! Clarabel's `CscMatrix::new_from_triplets` orders the entries by (column,
//! row) with a stable comparison sort through index closures, which took
//! about 6 % of a refinement's samples (README, the refinement section's
//! "Profiled again after the stop at the bound"). Two stable counting
//! sorts, by row and then by
//! column, give the same order in `O(entries + rows + columns)`, and
//! repeated positions are summed left to right in that order as there, so
//! the matrix is Clarabel's to the bit (a test).

use clarabel::algebra::CscMatrix;
use nlp::Triplets;

/// The `m × n` matrix of `entries`; repeated positions add up in the order
/// given, explicit zeros are kept.
///
/// # Panics
/// If an entry lies outside `m × n`.
pub(crate) fn csc_from_triplets(m: usize, n: usize, entries: &Triplets) -> CscMatrix<f64> {
    let by_row = stable_order(&entries.rows, m, 0..entries.len());
    let order = stable_order(&entries.cols, n, by_row.into_iter());
    let mut colptr = vec![0; n + 1];
    let mut rowval = Vec::with_capacity(entries.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(entries.len());
    let mut last = None;
    for k in order {
        let (row, col, value) = (entries.rows[k], entries.cols[k], entries.values[k]);
        match nzval.last_mut() {
            Some(sum) if last == Some((col, row)) => *sum += value,
            _ => {
                rowval.push(row);
                nzval.push(value);
                colptr[col + 1] += 1;
                last = Some((col, row));
            }
        }
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The indices of `sequence`, stably ordered by `keys[i] < buckets`.
fn stable_order(
    keys: &[usize],
    buckets: usize,
    sequence: impl Iterator<Item = usize>,
) -> Vec<usize> {
    let mut next = vec![0; buckets + 1];
    for &key in keys {
        assert!(
            key < buckets,
            "entry at {key} outside a dimension of {buckets}"
        );
        next[key + 1] += 1;
    }
    for b in 0..buckets {
        next[b + 1] += next[b];
    }
    let mut order = vec![0; keys.len()];
    for i in sequence {
        order[next[keys[i]]] = i;
        next[keys[i]] += 1;
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Entries with many repeats, values of mixed magnitude so that the
    /// order of a sum shows in its last bits.
    fn random_entries(rng: &mut rand_chacha::ChaCha8Rng, m: usize, n: usize) -> Triplets {
        let mut t = Triplets::default();
        for _ in 0..rng.random_range(0..400) {
            let scale = 10f64.powi(rng.random_range(-8..8));
            t.push(
                rng.random_range(0..m),
                rng.random_range(0..n),
                scale * rng.random::<f64>(),
            );
        }
        t
    }

    #[test]
    fn equals_clarabels_matrix_to_the_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200 {
            let (m, n) = (rng.random_range(1..12), rng.random_range(1..12));
            let t = random_entries(&mut rng, m, n);
            let ours = csc_from_triplets(m, n, &t);
            let theirs = CscMatrix::new_from_triplets(
                m,
                n,
                t.rows.clone(),
                t.cols.clone(),
                t.values.clone(),
            );
            assert_eq!((ours.m, ours.n), (theirs.m, theirs.n));
            assert_eq!(ours.colptr, theirs.colptr);
            assert_eq!(ours.rowval, theirs.rowval);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&ours.nzval), bits(&theirs.nzval));
        }
    }

    #[test]
    fn sums_repeats_and_orders_rows_within_columns() {
        let mut t = Triplets::default();
        t.push(2, 0, 1.0);
        t.push(0, 1, 4.0);
        t.push(1, 0, 2.0);
        t.push(2, 0, 0.5);
        let a = csc_from_triplets(3, 2, &t);
        assert_eq!(a.colptr, vec![0, 2, 3]);
        assert_eq!(a.rowval, vec![1, 2, 0]);
        assert_eq!(a.nzval, vec![2.0, 1.5, 4.0]);
    }

    #[test]
    #[should_panic(expected = "outside a dimension")]
    fn refuses_an_entry_outside_the_matrix() {
        let mut t = Triplets::default();
        t.push(3, 0, 1.0);
        csc_from_triplets(3, 1, &t);
    }
}
