//! Parameters of the motion planner, with units.

/// Parameters of the motion planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionParams {
    /// Plan in joint space at all (off: the controller goes straight at its goal).
    pub enabled: bool,
    /// The path keeps every link this far from every swept obstacle, mm. Typical: 15.
    pub margin_mm: f64,
    /// Joint-limit margin of the path's configurations, rad. Typical: 0.1.
    pub joint_margin_rad: f64,
    /// Collision checks along a segment every this much of the largest joint
    /// change, rad. Typical: 0.04.
    pub check_rad: f64,
    /// Longest extension of the trees (largest joint change), rad. Typical: 0.2.
    pub extend_rad: f64,
    /// Iterations of RRT-Connect per segment. Typical: 3000 (1000 found no path in
    /// scenes where 3000 did: 7 and 6 more grasped of 200 on suite seeds 1 and 2).
    pub max_iterations: usize,
    /// Probability of extending towards the other tree's root. Typical: 0.1.
    pub goal_bias: f64,
    /// Inverse-kinematics seeds per goal (the previous configuration first, then
    /// random ones). Typical: 8.
    pub goal_seeds: usize,
    /// Inverse-kinematics iterations per seed. Typical: 60.
    pub ik_iterations: usize,
    /// Shortcut attempts on a path. Typical: 60.
    pub shortcut_tries: usize,
    /// The guidance leaves the path and tracks the object in the plane once the
    /// end-effector is this close to the object (its latest estimate, not the
    /// path's goal, which the object has moved on from), mm. Typical: 60.
    pub handover_mm: f64,
    /// The guidance moves along the path at this joint speed (the largest joint's),
    /// rad/s. Typical: 1.
    pub follow_rad_s: f64,
    /// A configuration of the path counts as passed within this (largest joint), rad.
    /// Typical: 0.05 (0.15 cut the corners: `pipeline/follow.rs`).
    pub pass_rad: f64,
    /// The guidance heads for the point this far ahead on the path's current segment
    /// (the largest joint's change; never past the segment's end), rad. Typical: 0.2.
    pub lookahead_rad: f64,
    /// Plan anew when the goal has moved this far from the path's, mm. Typical: 60.
    pub replan_goal_mm: f64,
    /// Plan anew (or check the path is still clear) at most this often, s: the
    /// planner side runs at the observation rate and a plan takes milliseconds.
    /// Typical: 0.5.
    pub replan_every_s: f64,
}

impl Default for MotionParams {
    fn default() -> Self {
        Self {
            enabled: true,
            margin_mm: 15.0,
            joint_margin_rad: 0.1,
            check_rad: 0.04,
            extend_rad: 0.2,
            max_iterations: 3000,
            goal_bias: 0.1,
            goal_seeds: 8,
            ik_iterations: 60,
            shortcut_tries: 60,
            handover_mm: 60.0,
            follow_rad_s: 1.0,
            pass_rad: 0.05,
            lookahead_rad: 0.2,
            replan_goal_mm: 60.0,
            replan_every_s: 0.5,
        }
    }
}
