//! Finding the plant before the control starts (`docs/interface.md` 3.7): the main
//! thread reads `{prefix}/plant_description` until a valid description arrives, and
//! fits the scenario's algorithm to the arm it describes ([`Algorithm::fit`]).
//!
//! While it waits, the status thread already publishes (phase `waiting`, joint count
//! 0), and what it refuses on the way (another protocol version, bad fields) is
//! counted and reported like any refusal. A plant that publishes joint states but no
//! description within [`DESCRIPTION_GRACE`] is taken with the scenario's arm if its
//! joint count is the scenario's (with a warning), and refused otherwise.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use pursuit_interface::reject::FirstOfKind;
use pursuit_interface::{
    JointState, PlantDescription, ServiceNames, Topic, ValidPlantDescription, ValidationParams,
    open_node, subscriber,
};
use pursuit_rt::clock::monotonic_ns;
use tracing::{info, warn};

use crate::DaemonError;
use crate::scenario::{Algorithm, PlantMismatch};
use crate::shared::{Event, EventSink, Shared};

/// How long after a plant's first joint state the daemon waits for its description
/// (a plant publishes it before its first state; the margin covers start-up order).
pub const DESCRIPTION_GRACE: Duration = Duration::from_millis(500);
/// Poll period while waiting.
const POLL: Duration = Duration::from_millis(2);

/// What the search needs.
#[derive(Debug)]
pub struct Search<'a> {
    /// iceoryx2 config (prefix set).
    pub iceoryx2: &'a Config,
    /// Service names.
    pub names: &'a ServiceNames,
    /// The scenario's algorithm.
    pub scenario: &'a Algorithm,
    /// Acceptance ranges.
    pub validation: ValidationParams,
    /// Stop flag and counters.
    pub shared: &'a Shared,
    /// Give up (cleanly) at this instant (`--duration`).
    pub deadline: Option<Instant>,
}

/// The search's refusals: counted in `shared`, the first of each kind per topic
/// reported to the status thread.
struct Refusals<'a> {
    shared: &'a Shared,
    events: &'a mut EventSink,
    seen: [FirstOfKind; 2],
}

impl Refusals<'_> {
    fn refuse(&mut self, topic: Topic, rejection: pursuit_interface::Rejection) {
        let reason = rejection.reason();
        self.shared.count_rejection(reason);
        let slot = usize::from(topic == Topic::JointState);
        if self.seen[slot].first(reason) {
            self.events
                .push(self.shared, Event::Rejected { topic, rejection });
        }
    }
}

/// Waits for the plant and returns the algorithm fitted to it; `Ok(None)` when a stop
/// came (or the deadline passed) first.
pub fn find_plant(s: &Search, events: &mut EventSink) -> Result<Option<Algorithm>, DaemonError> {
    let ipc = |e| DaemonError::ipc("plant discovery", e);
    let node = open_node::<ipc::Service>(s.iceoryx2, "pursuitd-discover").map_err(ipc)?;
    let descriptions = subscriber::<_, PlantDescription>(&node, s.names).map_err(ipc)?;
    let states = subscriber::<_, JointState>(&node, s.names).map_err(ipc)?;
    info!(
        "waiting for a plant: its description on {}",
        s.names.get(Topic::PlantDescription)
    );
    let mut refusals = Refusals {
        shared: s.shared,
        events,
        seen: [FirstOfKind::new(); 2],
    };
    // (source id, joints, when) of the first valid joint state.
    let mut first_state: Option<(u32, usize, Instant)> = None;
    loop {
        if s.shared.stopping() || s.deadline.is_some_and(|d| Instant::now() >= d) {
            return Ok(None);
        }
        let now = monotonic_ns();
        let mut found: Option<ValidPlantDescription> = None;
        descriptions
            .for_each_new(|m| match m.validate(now, &s.validation) {
                Ok(v) => found = Some(v),
                Err(r) => refusals.refuse(Topic::PlantDescription, r),
            })
            .map_err(ipc)?;
        if let Some(d) = found {
            return fit(s.scenario, &d).map(Some);
        }
        states
            .for_each_new(|m| match m.validate(now, &s.validation, None) {
                Ok(v) => {
                    first_state.get_or_insert((v.header.source_id, v.joint_count, Instant::now()));
                }
                Err(r) => refusals.refuse(Topic::JointState, r),
            })
            .map_err(ipc)?;
        if let Some((source_id, joints, at)) = first_state
            && at.elapsed() >= DESCRIPTION_GRACE
        {
            return without_description(s.scenario, source_id, joints).map(Some);
        }
        std::thread::sleep(POLL);
    }
}

fn fit(scenario: &Algorithm, d: &ValidPlantDescription) -> Result<Algorithm, DaemonError> {
    let a = scenario.fit(d)?;
    let l = &a.limits;
    info!(
        "plant {:?} (source {}): {} joints, links {:?} mm (reach {:.1} mm), limits [{:.3}, {:.3}] rad, {:.3} rad/s on joint 1; scenario {}'s object comes within {:.1} mm",
        d.name(),
        d.header.source_id,
        d.joint_count,
        &d.link_length_mm[..d.joint_count],
        a.arm.reach(),
        l.min[0],
        l.max[0],
        l.max_velocity[0],
        a.name,
        a.task.closest_mm,
    );
    Ok(a)
}

fn without_description(
    scenario: &Algorithm,
    source_id: u32,
    joints: usize,
) -> Result<Algorithm, DaemonError> {
    if joints != scenario.joints() {
        return Err(PlantMismatch::NoDescription {
            source_id,
            joints,
            scenario_joints: scenario.joints(),
            scenario: scenario.name.clone(),
            waited_ms: DESCRIPTION_GRACE.as_millis() as u64,
        }
        .into());
    }
    warn!(
        "the plant (source {source_id}, {joints} joints) publishes no description on {{prefix}}/plant_description: using scenario {}'s link lengths {:?} mm",
        scenario.name,
        scenario.arm.lengths()
    );
    Ok(scenario.clone())
}

/// Whether the description `d` is of another arm than `model`'s (joint count, or a
/// link length more than 1e-6 mm apart): the planner thread checks every description
/// while the daemon runs, and the daemon stops on one (a restarted plant may be a
/// different arm; its limits come with every joint state and are checked there).
pub fn changed_arm(model: &Algorithm, d: &ValidPlantDescription) -> Option<PlantMismatch> {
    let ours = model.arm.lengths();
    let theirs = &d.link_length_mm[..d.joint_count];
    let same =
        ours.len() == theirs.len() && ours.iter().zip(theirs).all(|(a, b)| (a - b).abs() <= 1e-6);
    (!same).then(|| PlantMismatch::Changed {
        plant: d.name().to_owned(),
        source_id: d.header.source_id,
        joints: d.joint_count,
        lengths_mm: theirs.to_vec(),
        model_joints: ours.len(),
        model_lengths_mm: ours.to_vec(),
    })
}
