//! The arm thread: [`ArmSim`] served by the plant library's loop
//! ([`pursuit_plant::PlantLoop`]: its own iceoryx2 node and ports, a `Periodic` at
//! `arm.rate_hz`, one step and one `JointState` per period, first-of-kind logging,
//! dead-node clean-up).

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::Sender;

use iceoryx2::prelude::Config;
use pursuit_interface::ServiceNames;
use pursuit_plant::{LoopConfig, PlantLoop, PlantReport};
use pursuit_rt::rt::RtConfig;

use crate::arm::{ArmParams, ArmSim};
use crate::startup::{Ready, RunError};

/// iceoryx2 node name of the arm half.
pub const ARM_NODE: &str = "sim-plant-arm";

/// What the arm half did.
pub type ArmReport = PlantReport;

/// Everything the arm thread needs.
#[derive(Debug, Clone)]
pub struct ArmHalf {
    /// The arm.
    pub params: ArmParams,
    /// Rate, Hz.
    pub rate_hz: f64,
    /// Real-time setup for this thread.
    pub rt: RtConfig,
    /// iceoryx2 config (prefix set).
    pub config: Config,
    /// Service names.
    pub names: ServiceNames,
}

impl ArmHalf {
    /// Runs until `stop`; reports set-up success or failure on `ready` first.
    pub fn run(
        self,
        stop: &Arc<AtomicBool>,
        ready: &Sender<Result<Ready, RunError>>,
    ) -> Option<ArmReport> {
        let arm = ArmSim::new(self.params).into_guarded();
        let config = LoopConfig {
            iceoryx2: self.config,
            names: self.names,
            node_name: ARM_NODE.to_owned(),
            rate_hz: self.rate_hz,
            rt: self.rt,
        };
        let served = PlantLoop::new(arm, config).run(stop, |rt| {
            let _ = ready.send(Ok(Ready::Arm { rt: rt.clone() }));
        });
        match served {
            Ok(report) => Some(report),
            Err(e) => {
                let _ = ready.send(Err(RunError::Plant(e)));
                None
            }
        }
    }
}
