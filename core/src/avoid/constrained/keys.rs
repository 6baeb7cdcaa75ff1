//! The keys that name the QP's constraints from tick to tick (the warm start
//! matches them): joint bounds, the slack's bound; pair keys are in `pairs`.

/// Key of joint `i`'s lower bound (`+ 1`: upper bound) in the QP.
pub(super) const fn box_key(i: usize) -> u32 {
    2 * i as u32
}
/// Key of the slack's bound.
pub(super) const SLACK_KEY: u32 = 0xFFFF;
