//! Alternative circumferential-order assignments of measured peaks: the starts
//! a fit adds because merged peaks (modes closer than their bandwidth) shift
//! every order after them.
//!
//! From the assignment `b` (one order per peak, increasing): the whole list
//! shifted by `k ∈ {−2, −1, +1, +2}`, and — for each peak `j` taken as
//! several merged orders — the orders after it raised by `e ∈ {1, 2, 3}`,
//! alone or with the whole list shifted by +1 or +2. Lists with a negative
//! order, and repeats, are dropped; `b` itself is not returned.

/// Whole-list shifts tried.
pub const SHIFTS: [i64; 4] = [-2, -1, 1, 2];
/// Extra orders a merged peak may hide.
pub const MERGED: [i64; 3] = [1, 2, 3];

/// The alternatives to the assignment `base` (see the module documentation), in a
/// fixed order: shifts, then merged peaks by position.
pub fn variants(base: &[i64]) -> Vec<Vec<i64>> {
    let mut out: Vec<Vec<i64>> = Vec::new();
    let mut push = |v: Vec<i64>| {
        if v.iter().all(|o| *o >= 0) && v != base && !out.contains(&v) {
            out.push(v);
        }
    };
    for k in SHIFTS {
        push(base.iter().map(|o| o + k).collect());
    }
    for shift in [0, 1, 2] {
        for j in 1..base.len() {
            for e in MERGED {
                push(
                    base.iter()
                        .enumerate()
                        .map(|(i, o)| o + shift + if i >= j { e } else { 0 })
                        .collect(),
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifts_and_merged_peaks() {
        let v = variants(&[0, 1, 2]);
        assert_eq!(v[0], vec![1, 2, 3]);
        assert_eq!(v[1], vec![2, 3, 4]);
        // first peak hiding m = 0..3: the rest from 4
        assert!(v.contains(&vec![0, 4, 5]));
        // the second peak as two orders
        assert!(v.contains(&vec![0, 1, 3]));
        // no negative order, no repeat, not the base
        assert!(v.iter().all(|x| x.iter().all(|o| *o >= 0)));
        assert!(!v.contains(&vec![0, 1, 2]));
        let mut d = v.clone();
        d.sort();
        d.dedup();
        assert_eq!(d.len(), v.len());
        // down-shifts appear when the base allows them
        assert!(variants(&[2, 3]).contains(&vec![0, 1]));
        assert!(variants(&[]).is_empty());
    }
}
