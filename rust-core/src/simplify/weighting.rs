//! The weighting schemes of thesis Ch. 6 as schedules over a recorded
//! sequence: uniform (Eq. 6.1–6.2) and its target-exact rescaling
//! (METHOD.md §4), nonuniform (Eq. 6.3). They only compute *when* region
//! vertices may go; [`super`] re-runs the simplification under them.

use super::progressive::Sequence;

/// Region vertices left after `t` collapses, `t = 0..=len`.
pub fn region_counts(seq: &Sequence, in_region: &[bool]) -> Vec<u32> {
    let mut n = in_region.iter().filter(|&&r| r).count() as u32;
    let mut out = Vec::with_capacity(seq.len() + 1);
    out.push(n);
    for c in &seq.collapses {
        n -= in_region[c.removed as usize] as u32;
        out.push(n);
    }
    out
}

/// Eq. 6.1–6.2: the region collapses, ranked from the back (last = rank 0),
/// get rank `r/ω` and the order interpolated between the orders of the
/// neighbouring integer ranks. Returns the new orders, ascending.
///
/// The `m` region vertices the sequence never removes (those of the base
/// mesh) take part as virtual collapses at orders `len, len + 1, …` after
/// the end. As printed, without them, the schedule falls short by up to
/// `(ω − 1)·m` vertices at every target (METHOD.md §4: 11 of 60 at 5 % on
/// fertility, genus 4); with them it keeps ≈ `ω·n` at every resolution. The
/// virtual collapses never run.
pub fn uniform_orders(seq: &Sequence, in_region: &[bool], omega: f64) -> Vec<f64> {
    let mut orders: Vec<f64> = seq
        .collapses
        .iter()
        .enumerate()
        .filter(|(_, c)| in_region[c.removed as usize])
        .map(|(s, _)| s as f64)
        .collect();
    let removed = orders.len();
    let total = in_region.iter().filter(|&&r| r).count();
    orders.extend((0..total.saturating_sub(removed)).map(|j| (seq.len() + j) as f64));
    let k = orders.len();
    // order of rank r (r = 0 is the last region collapse)
    let order_of = |r: usize| orders[k - 1 - r];
    let mut out: Vec<f64> = (0..k)
        .map(|j| {
            let r = (k - 1 - j) as f64;
            let nr = r / omega;
            let lo = nr.floor() as usize;
            let hi = nr.ceil() as usize;
            if lo == hi {
                order_of(lo)
            } else {
                // Eq. 6.2 with r_i = lo, r_{i+1} = hi (unit spacing).
                (nr - lo as f64) * order_of(hi) + (hi as f64 - nr) * order_of(lo)
            }
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

/// `q(t)` = region collapses whose new order is before step `t`, `t = 0..=len`.
pub fn quota_from_orders(orders: &[f64], len: usize) -> Vec<u32> {
    let mut q = vec![0u32; len + 1];
    let mut j = 0;
    for (t, slot) in q.iter_mut().enumerate() {
        while j < orders.len() && orders[j] < t as f64 {
            j += 1;
        }
        *slot = j as u32;
    }
    q
}

/// The target-exact schedule of METHOD.md §4 for a target reached after `t_end`
/// collapses: goal `G = min(|R|, round(ω·n))` with `n` the unweighted region
/// count at `t_end`, `Q(t) = min(Q_T, round(q(t)·Q_T/q(T)))`, `Q_T = |R| − G`.
/// Returns `(Q, n, G)`.
pub fn exact_quota(q: &[u32], counts: &[u32], t_end: usize, omega: f64) -> (Vec<u32>, u32, u32) {
    let size = counts[0];
    let n = counts[t_end.min(counts.len() - 1)];
    let goal = ((omega * n as f64).round() as u64).min(size as u64) as u32;
    let q_t = size - goal;
    let qt_end = q[t_end.min(q.len() - 1)];
    let quota = q
        .iter()
        .enumerate()
        .map(|(t, &qt)| {
            let v = if qt_end > 0 {
                (qt as f64 * q_t as f64 / qt_end as f64).round()
            } else {
                (t as f64 * q_t as f64 / t_end.max(1) as f64).round()
            };
            (v as u32).min(q_t)
        })
        .collect();
    (quota, n, goal)
}

/// Eq. 6.3: per-vertex weights delay each collapse toward its ancestors in
/// the vertex hierarchy. For collapse `s` removing `u` with `ω = w[u]`,
/// `2^i < ω ≤ 2^(i+1)`: `õ = α·o_(i+1) + β·o_i`, `α = (ω − 2^i)/2^i`,
/// `β = (2^(i+1) − ω)/2^i`, `o_j` = the order of the `j`-th ancestor
/// (`o_0 = s`); ω is clamped to `2^(a_max)`. Returns the release step of
/// every vertex (0 for vertices the sequence never removes).
pub fn nonuniform_release(seq: &Sequence, weights: &[f64]) -> Vec<f64> {
    let m = seq.len();
    // parent[s]: the next collapse touching the vertex that s forms.
    let mut parent = vec![u32::MAX; m];
    let mut next_of = vec![u32::MAX; seq.n_vertices()];
    for (s, c) in seq.collapses.iter().enumerate().rev() {
        parent[s] = next_of[c.kept as usize];
        next_of[c.kept as usize] = s as u32;
        next_of[c.removed as usize] = s as u32;
    }
    let mut release = vec![0.0; seq.n_vertices()];
    let mut chain = Vec::new();
    for (s, c) in seq.collapses.iter().enumerate() {
        let w = weights[c.removed as usize];
        if w <= 1.0 {
            release[c.removed as usize] = s as f64;
            continue;
        }
        chain.clear();
        chain.push(s as f64);
        let mut a = parent[s];
        while a != u32::MAX && chain.len() < 64 {
            chain.push(a as f64);
            a = parent[a as usize];
        }
        let a_max = chain.len() - 1;
        // The root's own order stands for the end of the sequence.
        let w = w.min(2f64.powi(a_max as i32));
        let o = if a_max == 0 {
            s as f64
        } else {
            let i = ((w.log2().ceil() as i64 - 1).max(0) as usize).min(a_max - 1);
            let p = 2f64.powi(i as i32);
            let alpha = (w - p) / p;
            let beta = (2.0 * p - w) / p;
            alpha * chain[i + 1] + beta * chain[i]
        };
        release[c.removed as usize] = o;
    }
    release
}

/// Eq. 6.4: after splitting a vertex of cost `c_v`, its children's costs
/// `c1 ≥ c2` become `c_v ± (c1 − c2)/2` (same mean as the parent, same
/// difference). Returns them in the order given.
pub fn adjust_split_costs(c_v: f64, c1: f64, c2: f64) -> (f64, f64) {
    let h = (c1 - c2).abs() / 2.0;
    if c1 >= c2 {
        (c_v + h, c_v - h)
    } else {
        (c_v - h, c_v + h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolated_order_of_fig_6_2() {
        // Ranks 5..0 at orders 100, 300, 500, 600, 750, 900 (ascending order).
        // ω = 2: rank 5 → 2.5, between ranks 3 (500) and 2 (600) → 550.
        let r = (2.5f64 - 2.0) * 500.0 + (3.0 - 2.5) * 600.0;
        assert_eq!(r, 550.0);
        let seq = fake_sequence(&[100, 300, 500, 600, 750, 900], 1000);
        let mut region = vec![false; 1001];
        for v in [100, 300, 500, 600, 750, 900] {
            region[v] = true;
        }
        let o = uniform_orders(&seq, &region, 2.0);
        // ranks 0..5 → new ranks 0, .5, 1, 1.5, 2, 2.5
        assert_eq!(o, vec![550.0, 600.0, 675.0, 750.0, 825.0, 900.0]);
        let q = quota_from_orders(&o, 1000);
        assert_eq!(q[550], 0);
        assert_eq!(q[551], 1);
        assert_eq!(q[1000], 6);
    }

    #[test]
    fn exact_quota_hits_goal() {
        let counts: Vec<u32> = (0..=10).map(|t| 10 - t.min(10)).collect();
        let q: Vec<u32> = (0..=10).map(|t| t / 2).collect();
        let (qq, n, g) = exact_quota(&q, &counts, 8, 2.0);
        assert_eq!((n, g), (2, 4));
        assert_eq!(qq[8], 6);
        assert!(qq.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn eq_6_4_keeps_mean_and_difference() {
        let (a, b) = adjust_split_costs(10.0, 3.0, 1.0);
        assert_eq!((a, b), (11.0, 9.0));
        assert_eq!((a + b) / 2.0, 10.0);
        assert_eq!(a - b, 3.0 - 1.0);
        assert_eq!(adjust_split_costs(10.0, 1.0, 3.0), (9.0, 11.0));
    }

    /// A sequence where collapse `s` removes vertex `s` into vertex `s + 1`.
    fn fake_sequence(_region_orders: &[usize], m: usize) -> Sequence {
        let states = vec![[0.0f64; 3]; m + 1];
        let mut seq = Sequence::new(Vec::new(), &states);
        for s in 0..m {
            seq.collapses.push(super::super::progressive::Collapse {
                removed: s as u32,
                kept: s as u32 + 1,
                cost: s as f64,
                gone: [u32::MAX; 2],
                gone_corners: [[0; 3]; 2],
            });
        }
        seq
    }
}
