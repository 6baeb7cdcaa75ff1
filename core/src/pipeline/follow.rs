//! Following a motion plan's joint-space path: the carrot the guidance heads for.

use crate::types::*;

/// Where the guidance heads on a motion plan's path this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct FollowStep {
    /// The configuration to move towards, rad.
    pub target: Joints,
    /// The arm is on the last segment and within `pass` of the path's end.
    pub at_end: bool,
}

/// This tick's [`FollowStep`] on the path `w` (see [`path_carrot`] for `next`,
/// `lookahead` and `pass`). Short of the path's end, the target is the carrot moved
/// out to `lookahead` from the arm, so the arm moves at the follow speed and a soft
/// wish of the avoidance method (a comfort distance, a joint-limit band) cannot
/// hold it near the carrot.
pub(super) fn follow_step(
    w: &[Joints],
    next: &mut usize,
    q: &Joints,
    lookahead: f64,
    pass: f64,
) -> FollowStep {
    let (carrot, is_end) = path_carrot(w, next, q, lookahead, pass);
    let gap = (carrot - q).abs().max();
    let target = if !is_end && gap > 1e-9 && gap < lookahead {
        q + (carrot - q) * (lookahead / gap)
    } else {
        carrot
    };
    let last = w.len() - 1;
    FollowStep {
        target,
        at_end: *next == last && (w[last] - q).abs().max() <= pass,
    }
}

/// The carrot on the joint-space path `w` for an arm at `q` heading for `w[*next]`:
/// `q` projected on the segment that ends there, then `lookahead` rad (the largest
/// joint's change) further along that segment, at most to its end. The arm moves
/// on to the next segment once its projection reaches the end or it is within
/// `pass` rad (every joint) of it. Following the carrot keeps the arm on the
/// segments the planner checked; heading for the next configuration from wherever
/// the last one was passed cuts the corner by up to `pass` per joint, which on an
/// 8-joint arm moves the hand by a few hundred mm. Also returns whether the carrot
/// is the path's end.
fn path_carrot(
    w: &[Joints],
    next: &mut usize,
    q: &Joints,
    lookahead: f64,
    pass: f64,
) -> (Joints, bool) {
    let last = w.len() - 1;
    if last == 0 {
        return (w[0], true);
    }
    *next = (*next).clamp(1, last);
    loop {
        let (a, b) = (w[*next - 1], w[*next]);
        let ab = b - a;
        let l2 = ab.norm_squared();
        let s = if l2 > 0.0 {
            ((q - a).dot(&ab) / l2).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let passed = s >= 1.0 || (b - q).abs().max() <= pass;
        if passed && *next < last {
            *next += 1;
            continue;
        }
        let len = ab.abs().max();
        let ahead = if len > 0.0 {
            (s + lookahead.max(0.0) / len).min(1.0)
        } else {
            1.0
        };
        return (a + ab * ahead, *next == last && ahead >= 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn j(v: &[f64]) -> Joints {
        let mut q = Joints::zeros();
        q.as_mut_slice()[..v.len()].copy_from_slice(v);
        q
    }

    #[test]
    fn the_carrot_is_ahead_on_the_segment_and_never_past_its_end() {
        let w = [j(&[0.0, 0.0]), j(&[1.0, 0.0]), j(&[1.0, 1.0])];
        let mut next = 1;
        // Beside the first segment, a quarter along: the carrot is on it, 0.2 ahead.
        let (c, end) = path_carrot(&w, &mut next, &j(&[0.25, 0.1]), 0.2, 0.05);
        assert_eq!(next, 1);
        assert!(!end);
        assert!((c - j(&[0.45, 0.0])).norm() < 1e-12, "{c:?}");
        // Near the corner: the carrot stops at the corner, it does not cut it.
        let (c, end) = path_carrot(&w, &mut next, &j(&[0.9, 0.0]), 0.2, 0.05);
        assert_eq!(next, 1);
        assert!(!end, "a corner is not the path's end");
        assert!((c - w[1]).norm() < 1e-12, "{c:?}");
    }

    #[test]
    fn the_arm_moves_on_once_it_reaches_or_passes_a_configuration() {
        let w = [j(&[0.0, 0.0]), j(&[1.0, 0.0]), j(&[1.0, 1.0])];
        let mut next = 1;
        // Within `pass` of the corner: on to the second segment.
        let (c, end) = path_carrot(&w, &mut next, &j(&[0.97, 0.02]), 0.2, 0.05);
        assert_eq!(next, 2);
        assert!(!end);
        assert!((c - j(&[1.0, 0.22])).norm() < 1e-12, "{c:?}");
        // Projected past the end of the last segment: the carrot is the end.
        let (c, end) = path_carrot(&w, &mut next, &j(&[1.0, 1.3]), 0.2, 0.05);
        assert_eq!(next, 2);
        assert!(end);
        assert_eq!(c, w[2]);
    }

    #[test]
    fn a_one_configuration_path_is_its_own_carrot() {
        let w = [j(&[0.3, -0.2])];
        let mut next = 0;
        assert_eq!(
            path_carrot(&w, &mut next, &j(&[0.0, 0.0]), 0.2, 0.05),
            (w[0], true)
        );
    }

    #[test]
    fn the_target_is_kept_lookahead_from_the_arm_short_of_the_end() {
        let w = [j(&[0.0, 0.0]), j(&[1.0, 0.0]), j(&[1.0, 1.0])];
        let mut next = 1;
        // 0.1 short of a corner the carrot is the corner; the target is moved out
        // to 0.2 from the arm, towards it.
        let f = follow_step(&w, &mut next, &j(&[0.9, 0.0]), 0.2, 0.05);
        assert!((f.target - j(&[1.1, 0.0])).norm() < 1e-12, "{:?}", f.target);
        assert!(!f.at_end);
        // 0.1 short of the path's end the target is the end, not beyond it.
        next = 2;
        let f = follow_step(&w, &mut next, &j(&[1.0, 0.9]), 0.2, 0.05);
        assert_eq!(f.target, w[2]);
        assert!(!f.at_end);
        let f = follow_step(&w, &mut next, &j(&[1.0, 0.98]), 0.2, 0.05);
        assert!(f.at_end);
    }
}
