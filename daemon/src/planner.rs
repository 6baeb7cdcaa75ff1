//! The planner thread: its own iceoryx2 subscribers for observations and joint state,
//! its own [`ScenePlanner`]. It feeds every new valid observation to
//! `planner.observe`; once the history spans the observation phase (`observe_s`) it
//! plans on every new observation and at least at `planner_rate_hz`, with the arm's
//! current joints (`ScenePlanner::plan_at`: the path choice of eq. 22 and, when
//! `planner.motion` is on, a joint-space motion plan, made anew when the control
//! side reports the arm blocked, `Shared::blocked`), and writes the outcome into the
//! wait-free hand-off. The control thread never waits for it. With re-planning on
//! (`planner.replan`, the default) it keeps planning while the arm tracks, and the
//! control side's `Guidance::offer_plan` decides, with hysteresis, whether to change
//! paths; with it off it stops once the control side committed to the first plan
//! (`Shared::plan_accepted`), as the paper does.
//!
//! It validates what it reads like the control thread but does not count
//! rejections (the control thread counts each message once).
//!
//! It also watches the plant's description: a plant that describes another arm than
//! the one the daemon was fitted to at start (restarted or replaced on the prefix)
//! ends the thread with [`PlantMismatch::Changed`](crate::scenario::PlantMismatch),
//! and the daemon stops (with its final `HOLD`) rather than command a different arm
//! with the old model.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use iceoryx2::prelude::*;
use pursuit_core::Joints;
use pursuit_core::pipeline::{Observation as CoreObservation, PlanOutcome};
use pursuit_interface::{
    JointState, Observation, PlantDescription, SequenceTracker, ServiceNames, ValidationParams,
    open_node, subscriber,
};

use crate::DaemonError;
use crate::discover::changed_arm;
use crate::scenario::{Algorithm, to_core_observation};
use crate::shared::Shared;
use crate::stats::{PlannerRecord, PlannerSink};
use pursuit_rt::clock::monotonic_ns;
use pursuit_rt::handoff;

/// How often the planner thread looks for new messages.
pub const PLANNER_POLL: Duration = Duration::from_millis(5);

/// What the planner thread needs.
#[derive(Debug)]
pub struct PlannerSetup {
    /// iceoryx2 config (prefix set).
    pub iceoryx2: Config,
    /// Service names.
    pub names: ServiceNames,
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Planning rate once history suffices, Hz.
    pub rate_hz: f64,
    /// Acceptance ranges.
    pub validation: ValidationParams,
    /// Plans out.
    pub plans: handoff::Writer<PlanOutcome>,
    /// Compute times out.
    pub sink: PlannerSink,
    /// Shared flags.
    pub shared: Arc<Shared>,
}

/// Runs the planner thread until a stop is requested.
pub fn run_planner_thread(mut s: PlannerSetup) -> Result<(), DaemonError> {
    let node = open_node::<ipc::Service>(&s.iceoryx2, "pursuitd-planner")
        .map_err(|e| DaemonError::ipc("planner thread", e))?;
    let obs_sub = subscriber::<_, Observation>(&node, &s.names)
        .map_err(|e| DaemonError::ipc("planner thread", e))?;
    let state_sub = subscriber::<_, JointState>(&node, &s.names)
        .map_err(|e| DaemonError::ipc("planner thread", e))?;
    let description_sub = subscriber::<_, PlantDescription>(&node, &s.names)
        .map_err(|e| DaemonError::ipc("planner thread", e))?;
    let mut planner = s.algorithm.planner()?;
    let arm = s.algorithm.arm;
    planner.set_arm(arm, s.algorithm.limits);
    let replan = s.algorithm.pipeline.replan.enabled;
    let joints = s.algorithm.joints();
    let prediction = s.algorithm.pipeline.prediction;
    let observe_s = s.algorithm.pipeline.observe_s;
    let period_ns = (1e9 / s.rate_hz) as u64;
    let mut obs_seq = SequenceTracker::new();
    let mut state_seq = SequenceTracker::new();
    let mut q: Option<Joints> = None;
    let mut obs = CoreObservation::empty(0.0);
    let mut first_t: Option<f64> = None;
    let mut last_t = 0.0;
    let mut prev_len = 0;
    let mut last_plan_ns = 0u64;
    let mut runs = 0u64;
    let mut plans = 0u64;
    while !s.shared.stopping() {
        std::thread::sleep(PLANNER_POLL);
        let now = monotonic_ns();
        let mut changed = None;
        let _ = description_sub.for_each_new(|m| {
            if let Ok(d) = m.validate(now, &s.validation)
                && changed.is_none()
            {
                changed = changed_arm(&s.algorithm, &d);
            }
        });
        if let Some(e) = changed {
            tracing::error!("{e}");
            return Err(e.into());
        }
        // Every drained sample is validated, so a second (bad) publisher on a
        // service cannot hide the genuine one's samples.
        let _ = state_sub.for_each_new(|m| {
            if let Ok(v) = m.validate(now, &s.validation, Some(joints)) {
                if state_seq.accept(&v.header).is_err() {
                    // A restarted plant reusing its source id: start afresh.
                    state_seq.reset();
                    let _ = state_seq.accept(&v.header);
                }
                let mut qq = Joints::zeros();
                for i in 0..joints {
                    qq[i] = v.position_rad[i];
                }
                q = Some(qq);
            }
        });
        let mut new_obs = false;
        let _ = obs_sub.for_each_new(|m| {
            if let Ok(v) = m.validate(now, &s.validation) {
                if obs_seq.accept(&v.header).is_err() {
                    obs_seq.reset();
                    let _ = obs_seq.accept(&v.header);
                }
                to_core_observation(&v, &mut obs);
                if prediction && obs.object.is_some() {
                    planner.observe(&obs);
                    if planner.len() < prev_len || first_t.is_none() {
                        first_t = Some(obs.t);
                    }
                    prev_len = planner.len();
                    last_t = obs.t;
                    new_obs = true;
                }
            }
        });
        if !prediction || (!replan && s.shared.plan_accepted.load(Ordering::Relaxed)) {
            continue;
        }
        let Some(qq) = q else { continue };
        let span = first_t.map_or(0.0, |f| last_t - f);
        let due = new_obs || now.saturating_sub(last_plan_ns) >= period_ns;
        if span + 1e-9 < observe_s || !due {
            continue;
        }
        let t0 = monotonic_ns();
        let blocked = s.shared.blocked.load(Ordering::Relaxed);
        let outcome = planner.plan_at(&qq, &arm, blocked);
        let t1 = monotonic_ns();
        last_plan_ns = t1;
        s.sink.push(PlannerRecord {
            run: runs,
            compute_ns: t1.saturating_sub(t0),
        });
        runs += 1;
        if let Some(plan) = outcome {
            s.plans.write(plan);
            plans += 1;
            if plans == 1 {
                tracing::info!(
                    "planner: first plan after {span:.2} s of history: C{} ({} us)",
                    plan.choice.path_number(),
                    (t1 - t0) / 1000
                );
            }
        }
    }
    tracing::debug!("planner thread: {runs} runs, {plans} plans");
    Ok(())
}
