//! Following a motion plan's joint-space path: the carrot the guidance heads for.

use crate::types::*;

/// The carrot on the joint-space path `w` for an arm at `q` heading for `w[*next]`:
/// `q` projected on the segment that ends there, then `lookahead` rad (the largest
/// joint's change) further along that segment, at most to its end. The arm moves
/// on to the next segment once its projection reaches the end or it is within
/// `pass` rad (every joint) of it. Following the carrot keeps the arm on the
/// segments the planner checked; heading for the next configuration from wherever
/// the last one was passed cuts the corner by up to `pass` per joint, which on an
/// 8-joint arm moves the hand by a few hundred mm.
pub(super) fn path_carrot(
    w: &[Joints],
    next: &mut usize,
    q: &Joints,
    lookahead: f64,
    pass: f64,
) -> Joints {
    let last = w.len() - 1;
    if last == 0 {
        return w[0];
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
        return a + ab * ahead;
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
        let c = path_carrot(&w, &mut next, &j(&[0.25, 0.1]), 0.2, 0.05);
        assert_eq!(next, 1);
        assert!((c - j(&[0.45, 0.0])).norm() < 1e-12, "{c:?}");
        // Near the corner: the carrot stops at the corner, it does not cut it.
        let c = path_carrot(&w, &mut next, &j(&[0.9, 0.0]), 0.2, 0.05);
        assert_eq!(next, 1);
        assert!((c - w[1]).norm() < 1e-12, "{c:?}");
    }

    #[test]
    fn the_arm_moves_on_once_it_reaches_or_passes_a_configuration() {
        let w = [j(&[0.0, 0.0]), j(&[1.0, 0.0]), j(&[1.0, 1.0])];
        let mut next = 1;
        // Within `pass` of the corner: on to the second segment.
        let c = path_carrot(&w, &mut next, &j(&[0.97, 0.02]), 0.2, 0.05);
        assert_eq!(next, 2);
        assert!((c - j(&[1.0, 0.22])).norm() < 1e-12, "{c:?}");
        // Projected past the end of the last segment: the carrot is the end.
        let c = path_carrot(&w, &mut next, &j(&[1.0, 1.3]), 0.2, 0.05);
        assert_eq!(next, 2);
        assert_eq!(c, w[2]);
    }

    #[test]
    fn a_one_configuration_path_is_its_own_carrot() {
        let w = [j(&[0.3, -0.2])];
        let mut next = 0;
        assert_eq!(path_carrot(&w, &mut next, &j(&[0.0, 0.0]), 0.2, 0.05), w[0]);
    }
}
