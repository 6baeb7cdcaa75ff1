//! The one way through the pipeline's control side, for every loop that drives it
//! (the offline simulator, [`crate::sim`], and the daemon's control logic):
//!
//! 1. each observation: [`Driver::observe`];
//! 2. each plan the planner makes: [`Driver::offer`] (the newest replaces one not
//!    yet taken);
//! 3. [`Driver::hand_over`]: the plan held goes to the guidance once it takes plans
//!    (the observation phase is over; [`Driver::wants_plan`]);
//! 4. the adapter's faults and requests: [`Driver::set_hold`];
//! 5. one [`Driver::tick`] per control period.
//!
//! Where plans are made is the loop's own business: offline inline, when the
//! driver wants one; in the daemon on the planner thread, which hands them over
//! through a triple buffer. Allocation-free: the held plan is a fixed-size value.

use super::guidance::{Guidance, GuidanceOutput};
use super::types::{Observation, PlanOutcome};
use crate::types::Joints;

/// The guidance and the plan offered to it but not yet taken.
#[derive(Debug, Clone)]
pub struct Driver {
    guidance: Guidance,
    held: Option<PlanOutcome>,
}

impl Driver {
    /// A driver around `guidance`, holding no plan.
    pub fn new(guidance: Guidance) -> Self {
        Self {
            guidance,
            held: None,
        }
    }

    /// The guidance (phase, plan in force, path changes, blocked time).
    pub fn guidance(&self) -> &Guidance {
        &self.guidance
    }

    /// One observation of the object and obstacles.
    pub fn observe(&mut self, obs: &Observation) {
        self.guidance.observe(obs);
    }

    /// Whether the guidance takes plans at `t` (s).
    pub fn wants_plan(&self, t: f64) -> bool {
        self.guidance.wants_plan(t)
    }

    /// Offers `plan`; it is held until [`Driver::hand_over`] finds the guidance
    /// taking plans, and replaces a plan held before it.
    pub fn offer(&mut self, plan: PlanOutcome) {
        self.held = Some(plan);
    }

    /// Hands the plan held over to the guidance if it takes plans at `t` (s);
    /// returns whether it did.
    pub fn hand_over(&mut self, t: f64) -> bool {
        if !self.guidance.wants_plan(t) {
            return false;
        }
        match self.held.take() {
            Some(plan) => {
                self.guidance.offer_plan(plan, t);
                true
            }
            None => false,
        }
    }

    /// Holds the arm (a fault or a request) or lets it go on.
    pub fn set_hold(&mut self, hold: bool) {
        self.guidance.set_hold(hold);
    }

    /// One control tick at `t` (s) from the joints `q` (rad), `dt` (s) long.
    pub fn tick(&mut self, t: f64, q: &Joints, dt: f64) -> GuidanceOutput {
        self.guidance.tick(t, q, dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::PathChoice;
    use crate::scenario::{Scenario, builtin};
    use crate::types::{Point, Pose};

    /// A driver for fig12 (as built in), its observation phase (s) and start posture.
    fn fig12() -> (Driver, f64, Joints) {
        let text = builtin::text("fig12").expect("fig12 is built in");
        let cfg = Scenario::from_toml(text)
            .expect("fig12 loads")
            .sim_config(0.001)
            .expect("sim config");
        let g = Guidance::new(cfg.pipeline, cfg.true_arm, cfg.model_arm, cfg.limits);
        (Driver::new(g), cfg.pipeline.observe_s, cfg.initial)
    }

    /// The object seen at `t`, no obstacle.
    fn seen(t: f64) -> Observation {
        let mut o = Observation::empty(t);
        o.object = Some(Pose::new(400.0, 200.0, 0.0));
        o
    }

    #[test]
    fn a_plan_is_held_while_observing_and_the_newest_is_handed_over_once() {
        let (mut d, observe_s, q) = fig12();
        let older = PlanOutcome::only(0.2, PathChoice::Direct, Point::new(300.0, 300.0));
        let newer = PlanOutcome::only(0.4, PathChoice::Direct, Point::new(350.0, 250.0));
        // The observation phase starts at the first tick that has seen the object.
        d.observe(&seen(0.0));
        d.tick(0.0, &q, 0.001);
        d.offer(older);
        assert!(!d.wants_plan(0.5) && !d.hand_over(0.5), "observing: held");
        assert!(d.guidance().plan().is_none());
        d.offer(newer);
        let t = observe_s + 0.1;
        d.observe(&seen(t));
        assert!(d.hand_over(t), "handed over once the guidance takes plans");
        let taken = d.guidance().plan().map(|p| p.grasp_point);
        assert_eq!(
            taken,
            Some(newer.grasp_point),
            "the newest plan, not the older"
        );
        assert!(!d.hand_over(t + 0.01), "nothing is held any more");
    }
}
