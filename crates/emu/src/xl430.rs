//! The XL430-W250-T servos (being moved here from tb3-sim).

/// The goal velocity a servo runs with: its goal register held within its velocity limit
/// register (both raw 0.229 rpm units; the limit's sign is ignored).
#[must_use]
pub fn limit_goal(goal_raw: i32, limit_raw: i32) -> i32 {
    let limit = limit_raw.saturating_abs();
    goal_raw.clamp(-limit, limit)
}
