//! Distinct minima: leader clustering in log-parameter space.
//!
//! Points are visited in order of cost (ties by index); each joins the first
//! cluster whose leader (its lowest-cost point) is within `tolerance` in every
//! coordinate of `ln p` — the max-norm `max_j |ln p_j − ln q_j| ≤ tolerance` —
//! otherwise it leads a new cluster. Values below a per-parameter floor are
//! taken at the floor (a parameter driven towards 0 has no meaningful log).
//! The result depends only on the points and their order, never on timing.

/// A cluster: the indices of its points, leader first (lowest cost).
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Index of the lowest-cost point.
    pub leader: usize,
    /// Every member, leader first, in order of cost.
    pub members: Vec<usize>,
}

/// `ln max(p, floor)` per coordinate.
fn log_coordinates(p: &[f64], floor: &[f64]) -> Vec<f64> {
    p.iter()
        .zip(floor)
        .map(|(v, f)| v.max(*f).max(f64::MIN_POSITIVE).ln())
        .collect()
}

/// Cluster `points` (physical, positive values; `costs` beside them) in
/// log space with the max-norm `tolerance` (e.g. `ln 1.01` for 1 %); clusters
/// come out in order of their leader's cost. Non-finite costs are left out.
pub fn cluster(points: &[Vec<f64>], costs: &[f64], floor: &[f64], tolerance: f64) -> Vec<Cluster> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&i| costs[i].is_finite())
        .collect();
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
    let logs: Vec<Vec<f64>> = points.iter().map(|p| log_coordinates(p, floor)).collect();
    let mut out: Vec<Cluster> = Vec::new();
    for i in order {
        let near = out.iter_mut().find(|c| {
            logs[c.leader]
                .iter()
                .zip(&logs[i])
                .all(|(a, b)| (a - b).abs() <= tolerance)
        });
        match near {
            Some(c) => c.members.push(i),
            None => out.push(Cluster {
                leader: i,
                members: vec![i],
            }),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_by_relative_distance_and_orders_by_cost() {
        let pts = vec![
            vec![1.0, 100.0],
            vec![1.005, 100.4], // within 1 % of the first
            vec![2.0, 100.0],   // another minimum
            vec![1.0, 100.0],
            vec![1e-30, 100.0], // at the floor, with the next one
            vec![1e-20, 100.0],
        ];
        let costs = [0.5, 0.4, 0.1, f64::NAN, 3.0, 2.0];
        let floor = [1e-9, 1e-9];
        let c = cluster(&pts, &costs, &floor, 1.01f64.ln());
        assert_eq!(c.len(), 3, "{c:?}");
        assert_eq!(c[0].members, vec![2]);
        assert_eq!(c[1].members, vec![1, 0]);
        assert_eq!(c[2].members, vec![5, 4]);
        // the NaN-cost point is nowhere
        assert!(c.iter().all(|x| !x.members.contains(&3)));
    }

    #[test]
    fn ties_are_broken_by_index() {
        let pts = vec![vec![1.0], vec![3.0], vec![1.0]];
        let c = cluster(&pts, &[1.0, 1.0, 1.0], &[1e-9], 0.01);
        assert_eq!(c[0].members, vec![0, 2]);
        assert_eq!(c[1].members, vec![1]);
    }
}
