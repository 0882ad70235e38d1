//! Temporal event binding: which of the events that reached the focus of attention came from
//! one source (spec 6).
//!
//! These functions are pure: they take detection times (and, for the gated binder, each
//! event's latency jitter and share of the focus's salience) and return the indices of the
//! events they bind. [`crate::Ses::scan`] feeds them the spatially bound events.

/// The seed's temporal binding (Fig. 9) over detection times `ts` (any order) with threshold
/// `t_b`. Returns the indices into `ts` of the bound events, in ascending time order.
///
/// Sort the times, take k-th differences `D_k[i] = |ts[i+k] - ts[i]|` for k = 1, 2, ...;
/// while more than one `D_k` is below `t_b` go on to k + 1; if exactly one is, bind the k + 1
/// events it spans; if none is, bind the span of the smallest `D_(k-1)` (nothing at k = 1).
/// A single event is bound alone; ties between equal smallest differences go to the earliest.
///
/// # Example
/// ```
/// let ts = [22.0, 22.0, 26.0, 27.0, 27.0, 32.0];
/// let bound = ses_core::binding::dissertation(&ts, 3.0);
/// let times: Vec<f64> = bound.iter().map(|&i| ts[i]).collect();
/// assert_eq!(times, [26.0, 27.0, 27.0]);
/// ```
///
/// The loop runs in linear time after the sort: `D_k[i] < t_b` exactly when
/// `k <= len[i]`, where `len[i]` counts the later times within `t_b` of `ts[i]` (a difference
/// of sorted times never shrinks as `k` grows, rounding included). So more than one `D_k` is
/// below `t_b` exactly while `k` is at most the second-largest `len`, and the loop stops at the
/// next `k`; the tests check this against the loop as Fig. 9 writes it.
#[must_use]
pub fn dissertation(ts: &[f64], t_b: f64) -> Vec<usize> {
    let order = sorted_order(ts);
    let n = order.len();
    if n <= 1 {
        return order;
    }
    let sorted: Vec<f64> = order.iter().map(|&i| ts[i]).collect();
    let below = |i: usize, j: usize| (sorted[j] - sorted[i]).abs() < t_b;
    // len[i]: how many of the times after sorted[i] lie within t_b of it (two pointers: the
    // reach never moves back as i grows).
    let mut len = vec![0usize; n];
    let mut reach = 0;
    for (i, l) in len.iter_mut().enumerate() {
        reach = reach.max(i);
        while reach + 1 < n && below(i, reach + 1) {
            reach += 1;
        }
        *l = reach - i;
    }
    // The largest and second-largest len (the second over the other indices).
    let (mut first, mut second) = (0usize, 0usize);
    let mut at = 0;
    for (i, &l) in len.iter().enumerate() {
        if l > first {
            second = first;
            first = l;
            at = i;
        } else if l > second {
            second = l;
        }
    }
    // The first k with at most one D_k below t_b.
    let k = second + 1;
    if first >= k {
        // Exactly one: the span of the event with the longest reach.
        return order[at..=at + k].to_vec();
    }
    if k == 1 {
        return Vec::new();
    }
    // None: the span of the smallest D_(k-1), the earliest of equals.
    let previous: Vec<f64> = (0..=n - k).map(|i| (sorted[i + k - 1] - sorted[i]).abs()).collect();
    let i = argmin(&previous);
    order[i..=i + k - 1].to_vec()
}

/// Indices of `ts` sorted by time (stable for equal times).
fn sorted_order(ts: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..ts.len()).collect();
    order.sort_by(|&a, &b| ts[a].total_cmp(&ts[b]));
    order
}

fn argmin(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v < values[best] {
            best = i;
        }
    }
    best
}

/// One event as the gated binder sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateInput {
    /// Latency-corrected detection time, seconds.
    pub t_detect: f64,
    /// Standard deviation of the posting SPM's latency, seconds.
    pub jitter_secs: f64,
    /// The event's share of the focus node's salience.
    pub share: f64,
}

/// The project's temporal binder. Detection times are already corrected for each SPM's
/// mean latency, so events from one source differ only by latency jitter: sort them, split
/// wherever two consecutive times differ by more than `gate_sigmas * sqrt(s_a^2 + s_b^2)`
/// (never more than `t_b`), and bind the group that carries the largest total share of the
/// focus's salience (ties: the later group). Returns indices in ascending time order.
///
/// Against the seed's algorithm it needs no majority of close pairs: two sources presented a
/// second apart at nearly the same direction split cleanly, and the source the focus is on
/// wins by its salience rather than by which pairs happen to be closest.
#[must_use]
pub fn gated(events: &[GateInput], t_b: f64, gate_sigmas: f64) -> Vec<usize> {
    let ts: Vec<f64> = events.iter().map(|e| e.t_detect).collect();
    let order = sorted_order(&ts);
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for &i in &order {
        let joins = groups.last().and_then(|g| g.last()).is_some_and(|&prev| {
            let (a, b) = (&events[prev], &events[i]);
            let gate = (gate_sigmas * a.jitter_secs.hypot(b.jitter_secs)).min(t_b);
            (b.t_detect - a.t_detect).abs() <= gate
        });
        match groups.last_mut() {
            Some(group) if joins => group.push(i),
            _ => groups.push(vec![i]),
        }
    }
    let mut best: Option<(f64, Vec<usize>)> = None;
    for group in groups {
        let share: f64 = group.iter().map(|&i| events[i].share).sum();
        if best.as_ref().is_none_or(|(s, _)| share >= *s) {
            best = Some((share, group));
        }
    }
    best.map(|(_, g)| g).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fig. 9 as the seed writes it: every k-th difference, k = 1, 2, ...
    fn dissertation_loop(ts: &[f64], t_b: f64) -> Vec<usize> {
        let order = sorted_order(ts);
        let n = order.len();
        if n <= 1 {
            return order;
        }
        let sorted: Vec<f64> = order.iter().map(|&i| ts[i]).collect();
        let diffs = |k: usize| -> Vec<f64> { (0..n - k).map(|i| (sorted[i + k] - sorted[i]).abs()).collect() };
        let mut previous: Vec<f64> = Vec::new();
        let mut k = 1;
        loop {
            let d = diffs(k);
            let below: Vec<usize> = (0..d.len()).filter(|&i| d[i] < t_b).collect();
            match below.len() {
                0 => {
                    if k == 1 {
                        return Vec::new();
                    }
                    let i = argmin(&previous);
                    return order[i..=i + k - 1].to_vec();
                }
                1 => return order[below[0]..=below[0] + k].to_vec(),
                _ => {
                    previous = d;
                    k += 1;
                }
            }
        }
    }

    proptest::proptest! {
        /// The linear-time binder binds exactly what the loop of Fig. 9 binds: times on a
        /// coarse grid (many ties and equal differences), a fine one, and thresholds around
        /// the spacing.
        #[test]
        fn the_fast_binder_is_the_seeds_loop(
            coarse in proptest::collection::vec(0u8..40, 0..60),
            fine in proptest::collection::vec(-1e3f64..1e3, 0..40),
            t_b in 0.0f64..20.0,
            scale in proptest::sample::select(vec![0.25, 0.5, 1.0, 0.1]),
        ) {
            let grid: Vec<f64> = coarse.iter().map(|&c| f64::from(c) * scale).collect();
            proptest::prop_assert_eq!(dissertation(&grid, t_b), dissertation_loop(&grid, t_b));
            proptest::prop_assert_eq!(dissertation(&fine, t_b * 50.0), dissertation_loop(&fine, t_b * 50.0));
        }
    }

    fn times(ts: &[f64], idx: &[usize]) -> Vec<f64> {
        idx.iter().map(|&i| ts[i]).collect()
    }

    #[test]
    fn dissertation_test_vector_binds_26_27_27() {
        let ts = [22.0, 22.0, 26.0, 27.0, 27.0, 32.0];
        assert_eq!(times(&ts, &dissertation(&ts, 3.0)), [26.0, 27.0, 27.0]);
        // Order of input does not matter.
        let shuffled = [27.0, 32.0, 22.0, 26.0, 22.0, 27.0];
        assert_eq!(times(&shuffled, &dissertation(&shuffled, 3.0)), [26.0, 27.0, 27.0]);
    }

    #[test]
    fn dissertation_edge_cases() {
        assert!(dissertation(&[], 3.0).is_empty());
        assert_eq!(dissertation(&[5.0], 3.0), [0]);
        assert_eq!(dissertation(&[5.0, 6.0], 3.0), [0, 1]);
        assert!(dissertation(&[5.0, 9.0], 3.0).is_empty(), "two events further apart than T_B");
        // All within T_B: everything is bound.
        assert_eq!(dissertation(&[1.0, 1.5, 2.0, 2.5], 3.0).len(), 4);
        // None within T_B at k = 1.
        assert!(dissertation(&[0.0, 10.0, 20.0], 3.0).is_empty());
        // Exactly T_B apart is not below T_B.
        assert!(dissertation(&[0.0, 3.0], 3.0).is_empty());
    }

    #[test]
    fn dissertation_falls_back_to_the_smallest_previous_difference() {
        // D1 = [1, 1, 1, 1] (four below), D2 = [2, 2, 2] with t_b = 1.5: none below, so the
        // smallest D1 wins, the first of the ties: events 0 and 1.
        let ts = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(dissertation(&ts, 1.5), [0, 1]);
        // Ties: D1 = [0, 5, 0] has two below; D2 = [5, 5] none: smallest D1 is index 0.
        let ts = [1.0, 1.0, 6.0, 6.0];
        assert_eq!(dissertation(&ts, 3.0), [0, 1]);
    }

    fn gi(t: f64, share: f64) -> GateInput {
        GateInput { t_detect: t, jitter_secs: 0.1, share }
    }

    #[test]
    fn gated_splits_two_sources_and_keeps_the_salient_one() {
        let events = [gi(10.0, 0.1), gi(10.05, 0.1), gi(10.1, 0.1), gi(11.0, 0.3), gi(11.1, 0.2), gi(11.02, 0.2)];
        let bound = gated(&events, 3.0, 3.0);
        assert_eq!(bound, [3, 5, 4]);
    }

    #[test]
    fn gated_edge_cases() {
        assert!(gated(&[], 3.0, 3.0).is_empty());
        assert_eq!(gated(&[gi(1.0, 1.0)], 3.0, 3.0), [0]);
        // The gate never exceeds t_b, however large the jitter.
        let wide = [
            GateInput { t_detect: 0.0, jitter_secs: 10.0, share: 0.5 },
            GateInput { t_detect: 2.0, jitter_secs: 10.0, share: 0.5 },
        ];
        assert_eq!(gated(&wide, 1.0, 3.0).len(), 1);
        assert_eq!(gated(&wide, 3.0, 3.0).len(), 2);
    }
}
