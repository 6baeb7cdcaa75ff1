//! Region division (eq. 11), feasibility (eqs. 21-22) and the optimized path (Fig. 6),
//! section 3.1 read with READING.md "Region division and feasibility".
//!
//! 1. **Region division (eq. 11).** `S` is the polygon `O O_1 ... O_n A` (arm joints
//!    at planning time, then the object's current position `A`). It may
//!    self-intersect; an obstacle's *current* centre is inside `S` under the
//!    nonzero winding rule (Hormann & Agathos), boundary counting as inside.
//! 2. **Sweep.** Ray `A'O_n` rotates clockwise about the grasp point `A'` until it
//!    reaches ray `A'O`. The obstacles inside `S` are ordered by the angle at which
//!    the ray meets their *predicted* centres `B', C', ...` (ties: nearer `A'` first,
//!    then by position, so the result does not depend on the input order).
//!    **Out of the wedge:** an obstacle inside `S` whose predicted centre the sweep
//!    never meets (it lies clockwise beyond ray `A'O`) is not swept: it is neither a
//!    via point nor a vertex of any polygon. Such an obstacle lies on the far side of
//!    the line the arm closes on when it grasps, so the arm does not have to wrap
//!    around it; [`Plan::in_wedge`] reports it. If `A' = O_n` exactly nothing is
//!    swept; if `A' = O` the sweep is a full turn.
//! 3. **Candidates.** `C1` goes straight `O_n -> A'`; `C(k+1)` goes via the `k`-th
//!    swept obstacle, `O_n -> B' -> A'`. The polygon limiting `C1` is `O, A'` and
//!    every swept predicted centre in sweep order; the one limiting `C(k+1)` is `O,
//!    A'` and the swept centres after the `k`-th (Fig. 5c: `OA'B'C'D'` limits `C1`,
//!    `OA'C'D'` limits `C2`, `OA'D'` limits `C3`, `C4` has none).
//! 4. **Convexity (eq. 21)** after orienting the polygon counter-clockwise, plus a
//!    turning check (see [`crate::geometry::is_convex`]). **Non-convex polygons**
//!    follow [`NonConvexPolicy`]; the default uses the convex hull: the arm must go
//!    around every obstacle of the polygon, and the shortest closed curve around
//!    them all is the hull's boundary, so its perimeter is the honest `L_j`.
//!    Fewer than 3 vertices: no influence (feasible).
//! 5. **Feasibility (eq. 22):** `F_j = L_j - |OA'| - sum l_p + delta`, feasible when
//!    `F_j < 0`. With the predictions' 1-sigma radii ([`Uncertainty`], [`plan_uncertain`])
//!    `delta` grows by [`PlannerParams::uncertainty_sigmas`] standard deviations of
//!    `L_j - |OA'|`, so an uncertain prediction plans more cautiously.
//! 6. **Optimized path (Fig. 6):** the feasible candidate of least length
//!    (`|O_n B'| + |B' A'|`, or `|O_n A'|` for `C1`); ties go to the lower path
//!    number. With [`PlannerParams::check_reach`], a grasp point farther from `O`
//!    than `sum l_p` gives no choice.
//!
//! [`plan`] and [`plan_into`] allocate nothing: every buffer is a fixed array sized
//! by [`MAX_OBSTACLES`] / [`MAX_JOINTS`].

mod candidate;
mod limit;
mod params;
mod sweep;
#[cfg(test)]
mod tests;

use crate::geometry;
use crate::types::*;
use sweep::Wedge;
use thiserror::Error;

pub use candidate::{Candidate, Influence, PathId};
pub use params::{NonConvexPolicy, POLYGON_CAPACITY, PlannerParams};

/// Most candidate paths: `C1` plus one via each obstacle.
pub const MAX_CANDIDATES: usize = MAX_OBSTACLES + 1;
/// Most arm points `O_0 ..= O_n` in [`PlanInput::joints`].
pub const MAX_ARM_POINTS: usize = MAX_JOINTS + 1;
/// Fewest arm points: the base and the end-effector.
pub const MIN_ARM_POINTS: usize = 2;

/// What the planner sees at planning time. All points in mm, world frame.
#[derive(Debug, Clone, Copy)]
pub struct PlanInput<'a> {
    /// Arm points `O_0` (base, the paper's `O`) `..= O_n` (end-effector),
    /// [`MIN_ARM_POINTS`] to [`MAX_ARM_POINTS`] of them (e.g.
    /// [`crate::arm::Frames::points`]).
    pub joints: &'a [Point],
    /// `sum l_p`, the arm's reach, mm (eq. 22).
    pub reach_mm: f64,
    /// The object's current position `A`, mm (closes `S`).
    pub object_now: Point,
    /// The predicted grasp position `A'`, mm.
    pub grasp_point: Point,
    /// Current obstacle centres `B, C, D, E, ...`, mm (region division, eq. 11).
    pub obstacles_now: &'a [Point],
    /// Predicted obstacle centres `B', C', ...` when the object is grasped, mm: same
    /// order and length as `obstacles_now` (sweep, polygons, path lengths).
    pub obstacles_at_grasp: &'a [Point],
}

/// How uncertain the predicted positions of a [`PlanInput`] are: the 1-sigma
/// radius of each (the per-axis standard deviation of an isotropic Gaussian
/// error, [`crate::predict::Predictor::predict_with_radius`]), mm. The default is
/// certain.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Uncertainty<'a> {
    /// Of the grasp point `A'`.
    pub grasp_mm: f64,
    /// Of each of `obstacles_at_grasp` (same order and length), or empty.
    pub obstacles_mm: &'a [f64],
}

/// Why [`plan`] refused its input.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum PlanError {
    /// Wrong number of arm points.
    #[error("the arm needs {min} to {max} points O_0 ..= O_n, got {got}")]
    JointPoints { got: usize, min: usize, max: usize },
    /// More obstacles than the fixed buffers hold.
    #[error("{got} obstacles given, at most {max} are supported")]
    TooManyObstacles { got: usize, max: usize },
    /// `obstacles_now` and `obstacles_at_grasp` differ in length.
    #[error("{now} current obstacle centres but {at_grasp} predicted ones")]
    ObstacleCountMismatch { now: usize, at_grasp: usize },
    /// A point with a NaN or infinite coordinate.
    #[error("{field}[{index}] = ({x}, {y}) mm is not finite")]
    NonFinitePoint {
        field: &'static str,
        index: usize,
        x: f64,
        y: f64,
    },
    /// A reach that is not a finite positive length.
    #[error("reach {reach_mm} mm must be finite and > 0")]
    Reach { reach_mm: f64 },
    /// A radius of [`Uncertainty`] that is negative or not finite, or a list of
    /// obstacle radii of the wrong length.
    #[error("uncertainty {field}[{index}] = {value} mm must be finite and >= 0 (one per obstacle)")]
    Radius {
        field: &'static str,
        index: usize,
        value: f64,
    },
    /// A parameter outside its domain.
    #[error("parameter {name} = {value} is not valid: {why}")]
    Parameter {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
}

/// Why a plan chose no path.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum NoChoice {
    /// No candidate satisfies eq. 22.
    #[error("none of the {candidates} candidate paths is feasible (eq. 22)")]
    NoFeasiblePath { candidates: usize },
    /// `|OA'|` exceeds the reach ([`PlannerParams::check_reach`]).
    #[error("the grasp point is {distance_mm} mm from the base, beyond the reach {reach_mm} mm")]
    GraspOutOfReach { distance_mm: f64, reach_mm: f64 },
}

/// The result of planning: every candidate, the region division and the sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    obstacles: usize,
    inside: [bool; MAX_OBSTACLES],
    in_wedge: [bool; MAX_OBSTACLES],
    sweep_angle: [f64; MAX_OBSTACLES],
    sweep: [usize; MAX_OBSTACLES],
    swept: usize,
    wedge_rad: Option<f64>,
    grasp_distance_mm: f64,
    candidates: [Candidate; MAX_CANDIDATES],
    count: usize,
    chosen: Result<usize, NoChoice>,
}

impl Default for Plan {
    fn default() -> Self {
        Self::new()
    }
}

impl Plan {
    /// An empty plan (no obstacles, no candidates, nothing chosen), to be filled by
    /// [`plan_into`].
    pub const fn new() -> Self {
        Self {
            obstacles: 0,
            inside: [false; MAX_OBSTACLES],
            in_wedge: [false; MAX_OBSTACLES],
            sweep_angle: [0.0; MAX_OBSTACLES],
            sweep: [0; MAX_OBSTACLES],
            swept: 0,
            wedge_rad: None,
            grasp_distance_mm: 0.0,
            candidates: [Candidate::EMPTY; MAX_CANDIDATES],
            count: 0,
            chosen: Err(NoChoice::NoFeasiblePath { candidates: 0 }),
        }
    }

    /// All candidates, `C1` first, then in sweep order.
    pub fn candidates(&self) -> &[Candidate] {
        &self.candidates[..self.count]
    }

    /// The optimized path, if one was chosen.
    pub fn chosen(&self) -> Option<&Candidate> {
        self.chosen.ok().map(|i| &self.candidates[i])
    }

    /// The optimized path, or why there is none.
    pub fn choice(&self) -> Result<&Candidate, NoChoice> {
        self.chosen.map(|i| &self.candidates[i])
    }

    /// Eq. 11 per input obstacle: its current centre is inside `S`.
    pub fn inside_s(&self) -> &[bool] {
        &self.inside[..self.obstacles]
    }

    /// Per input obstacle: the sweep meets its predicted centre (it lies in the
    /// wedge from ray `A'O_n` clockwise to ray `A'O`). Swept = inside `S` and in the
    /// wedge.
    pub fn in_wedge(&self) -> &[bool] {
        &self.in_wedge[..self.obstacles]
    }

    /// Per input obstacle: clockwise angle from ray `A'O_n` to its predicted centre,
    /// rad in `[0, 2 pi)` (0 when nothing is swept because `A' = O_n`).
    pub fn sweep_angles_rad(&self) -> &[f64] {
        &self.sweep_angle[..self.obstacles]
    }

    /// Indices of the swept obstacles (inside `S` and in the wedge), in sweep order.
    pub fn sweep_order(&self) -> &[usize] {
        &self.sweep[..self.swept]
    }

    /// Angle of the sweep wedge, rad (`None` when `A' = O_n`).
    pub fn wedge_rad(&self) -> Option<f64> {
        self.wedge_rad
    }

    /// `|OA'|`, mm.
    pub fn grasp_distance_mm(&self) -> f64 {
        self.grasp_distance_mm
    }
}

/// Plans (section 3.1, Fig. 6); see the module documentation for the steps.
pub fn plan(input: &PlanInput, params: &PlannerParams) -> Result<Plan, PlanError> {
    plan_uncertain(input, &Uncertainty::default(), params)
}

/// [`plan`] with the predictions' uncertainty widening eq. 22.
pub fn plan_uncertain(
    input: &PlanInput,
    uncertainty: &Uncertainty,
    params: &PlannerParams,
) -> Result<Plan, PlanError> {
    let mut out = Plan::new();
    plan_into_uncertain(input, uncertainty, params, &mut out)?;
    Ok(out)
}

/// [`plan`] into a caller-owned [`Plan`] (avoids moving the ~8.5 kB result). On error
/// `out` is left unchanged.
pub fn plan_into(
    input: &PlanInput,
    params: &PlannerParams,
    out: &mut Plan,
) -> Result<(), PlanError> {
    plan_into_uncertain(input, &Uncertainty::default(), params, out)
}

/// [`plan_uncertain`] into a caller-owned [`Plan`].
pub fn plan_into_uncertain(
    input: &PlanInput,
    uncertainty: &Uncertainty,
    params: &PlannerParams,
    out: &mut Plan,
) -> Result<(), PlanError> {
    validate(input, params)?;
    validate_uncertainty(uncertainty, input.obstacles_now.len())?;
    let n = input.obstacles_now.len();
    let base = input.joints[0];
    let tip = input.joints[input.joints.len() - 1];
    let grasp = input.grasp_point;
    let at_grasp = input.obstacles_at_grasp;

    // Eq. 11: region division with S = O O_1 ... O_n A.
    let mut s = [Point::zeros(); MAX_ARM_POINTS + 1];
    let m = input.joints.len();
    s[..m].copy_from_slice(input.joints);
    s[m] = input.object_now;
    let s = &s[..=m];
    out.obstacles = n;
    for i in 0..n {
        out.inside[i] = geometry::point_in_polygon(input.obstacles_now[i], s);
    }

    // Sweep of ray A'O_n clockwise about A', finishing at A'O.
    let wedge = Wedge::new(grasp, tip, base);
    out.wedge_rad = wedge.map(|w| w.end_rad);
    out.swept = 0;
    for i in 0..n {
        let (angle, meets) = match &wedge {
            Some(w) => {
                let a = w.angle(at_grasp[i]);
                (a, w.contains(a))
            }
            None => (0.0, false),
        };
        out.sweep_angle[i] = angle;
        out.in_wedge[i] = meets;
        if out.inside[i] && meets {
            out.sweep[out.swept] = i;
            out.swept += 1;
        }
    }
    sweep::sort_by_sweep(
        &mut out.sweep[..out.swept],
        &out.sweep_angle[..n],
        at_grasp,
        grasp,
    );

    // Candidates C1 .. C(swept+1): polygon O, A', then the swept centres after k.
    let oa = (grasp - base).norm();
    out.grasp_distance_mm = oa;
    let mut poly = [Point::zeros(); POLYGON_CAPACITY];
    poly[0] = base;
    poly[1] = grasp;
    // The vertices' 1-sigma radii (O is the arm's base: certain).
    let mut radii = [0.0; POLYGON_CAPACITY];
    radii[1] = uncertainty.grasp_mm;
    let obstacle_radius = |i: usize| uncertainty.obstacles_mm.get(i).copied().unwrap_or(0.0);
    out.count = out.swept + 1;
    for c in 0..out.count {
        // Candidate c (0 = C1) is limited by the swept obstacles c.. (for c >= 1,
        // those after the via obstacle sweep[c - 1]).
        let later = &out.sweep[c..out.swept];
        for (k, &i) in later.iter().enumerate() {
            poly[2 + k] = at_grasp[i];
            radii[2 + k] = obstacle_radius(i);
        }
        let m = 2 + later.len();
        let e = limit::evaluate_uncertain(&poly[..m], &radii[..m], oa, input.reach_mm, params);
        let via = c.checked_sub(1).map(|k| out.sweep[k]);
        let via_point = via.map(|i| at_grasp[i]);
        let length_mm = match via_point {
            None => (grasp - tip).norm(),
            Some(b) => (b - tip).norm() + (grasp - b).norm(),
        };
        out.candidates[c] = Candidate {
            path: PathId(c + 1),
            via,
            via_point,
            length_mm,
            ..e
        };
    }

    // Fig. 6: the shortest feasible candidate.
    out.chosen = if params.check_reach && oa > input.reach_mm {
        Err(NoChoice::GraspOutOfReach {
            distance_mm: oa,
            reach_mm: input.reach_mm,
        })
    } else {
        let mut best: Option<usize> = None;
        for (c, cand) in out.candidates().iter().enumerate() {
            if cand.feasible && best.is_none_or(|b| cand.length_mm < out.candidates[b].length_mm) {
                best = Some(c);
            }
        }
        best.ok_or(NoChoice::NoFeasiblePath {
            candidates: out.count,
        })
    };
    Ok(())
}

fn validate_uncertainty(u: &Uncertainty, obstacles: usize) -> Result<(), PlanError> {
    let bad = |v: f64| !(v.is_finite() && v >= 0.0);
    if bad(u.grasp_mm) {
        return Err(PlanError::Radius {
            field: "grasp_mm",
            index: 0,
            value: u.grasp_mm,
        });
    }
    if !u.obstacles_mm.is_empty() && u.obstacles_mm.len() != obstacles {
        return Err(PlanError::Radius {
            field: "obstacles_mm",
            index: u.obstacles_mm.len(),
            value: f64::NAN,
        });
    }
    match u.obstacles_mm.iter().position(|&r| bad(r)) {
        Some(index) => Err(PlanError::Radius {
            field: "obstacles_mm",
            index,
            value: u.obstacles_mm[index],
        }),
        None => Ok(()),
    }
}

fn validate(input: &PlanInput, params: &PlannerParams) -> Result<(), PlanError> {
    let m = input.joints.len();
    if !(MIN_ARM_POINTS..=MAX_ARM_POINTS).contains(&m) {
        return Err(PlanError::JointPoints {
            got: m,
            min: MIN_ARM_POINTS,
            max: MAX_ARM_POINTS,
        });
    }
    let n = input.obstacles_now.len();
    if n > MAX_OBSTACLES {
        return Err(PlanError::TooManyObstacles {
            got: n,
            max: MAX_OBSTACLES,
        });
    }
    if input.obstacles_at_grasp.len() != n {
        return Err(PlanError::ObstacleCountMismatch {
            now: n,
            at_grasp: input.obstacles_at_grasp.len(),
        });
    }
    let fields: [(&'static str, &[Point]); 5] = [
        ("joints", input.joints),
        ("object_now", core::slice::from_ref(&input.object_now)),
        ("grasp_point", core::slice::from_ref(&input.grasp_point)),
        ("obstacles_now", input.obstacles_now),
        ("obstacles_at_grasp", input.obstacles_at_grasp),
    ];
    for (field, points) in fields {
        if let Some((index, p)) = points
            .iter()
            .enumerate()
            .find(|(_, p)| !(p.x.is_finite() && p.y.is_finite()))
        {
            return Err(PlanError::NonFinitePoint {
                field,
                index,
                x: p.x,
                y: p.y,
            });
        }
    }
    if !(input.reach_mm.is_finite() && input.reach_mm > 0.0) {
        return Err(PlanError::Reach {
            reach_mm: input.reach_mm,
        });
    }
    if !params.delta_mm.is_finite() {
        return Err(PlanError::Parameter {
            name: "delta_mm",
            value: params.delta_mm,
            why: "must be finite",
        });
    }
    if !(params.uncertainty_sigmas.is_finite() && params.uncertainty_sigmas >= 0.0) {
        return Err(PlanError::Parameter {
            name: "uncertainty_sigmas",
            value: params.uncertainty_sigmas,
            why: "must be finite and >= 0",
        });
    }
    if !(params.convexity_tol_mm2.is_finite() && params.convexity_tol_mm2 >= 0.0) {
        return Err(PlanError::Parameter {
            name: "convexity_tol_mm2",
            value: params.convexity_tol_mm2,
            why: "must be finite and >= 0",
        });
    }
    Ok(())
}
