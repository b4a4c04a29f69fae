//! One input through one reader, as the commands that read files use it. `Ok` is an accepted
//! input, `Err` a rejected one with the reader's message; a panic unwinds to the caller.
//!
//! - MDP JSON: `mdp_json::parse` (the default budget) and `parse_with_budget` with a 32 MiB
//!   budget; an accepted MDP of at most 2000 state-action pairs with true weights is then solved
//!   as `ilirl mdp solve` does (soft value iteration, the feature expectation).
//! - `.rrd`: the bytes written to a scratch file, opened as `ilirl check` does, requiring a
//!   complete file and allowing a damaged one; every scalar series of an opened file read.
//! - MCAP: `mcap_ros2::decode` for the Panda's joints (`ilirl robot --recordings`).
//! - URDF: the kinematics loader (`panda_chain_from_str`; an accepted chain's forward
//!   kinematics at the middle of its limits) and `Scene::from_urdf_str` with the default scene
//!   parameters (an accepted scene set to that configuration and stepped 3 times).

use std::path::PathBuf;

use super::Reader;
use ilirl_core::irl::occupancy::try_feature_expectation;
use ilirl_core::irl::{SoftSolver, SoftViParams};
use ilirl_io::{mcap_ros2, mdp_json};
use ilirl_record::read::{Completeness, RrdScalars};

/// Largest MDP (state-action pairs) an accepted input is also solved for.
const SOLVE_MAX_PAIRS: usize = 2000;

/// A reader with its scratch file.
pub struct Target {
    reader: Reader,
    scratch: PathBuf,
}

impl Target {
    pub fn new(reader: Reader, scratch: PathBuf) -> Target {
        Target { reader, scratch }
    }

    /// Run `bytes` through the reader.
    pub fn run(&self, bytes: &[u8]) -> Result<(), String> {
        match self.reader {
            Reader::MdpJson => mdp(&String::from_utf8_lossy(bytes)),
            Reader::Rrd => self.rrd(bytes),
            Reader::Mcap => mcap_ros2::decode(bytes, &ilirl_robot::PANDA_JOINTS)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            Reader::Urdf => urdf(&String::from_utf8_lossy(bytes)),
        }
    }

    fn rrd(&self, bytes: &[u8]) -> Result<(), String> {
        std::fs::write(&self.scratch, bytes)
            .map_err(|e| format!("SCRATCH FILE: {}: {e}", self.scratch.display()))?;
        let damaged = RrdScalars::open_with(&self.scratch, Completeness::AllowDamaged);
        if let Ok(rrd) = &damaged {
            for path in rrd.paths() {
                rrd.series(path).map_err(|e| format!("{e:#}"))?;
            }
        }
        let whole = RrdScalars::open_with(&self.scratch, Completeness::Require)
            .map_err(|e| e.to_string())?;
        whole.all_series().map_err(|e| format!("{e:#}"))?;
        damaged.map(|_| ()).map_err(|e| e.to_string())
    }
}

fn mdp(text: &str) -> Result<(), String> {
    let small = mdp_json::MemoryBudget {
        max_bytes: 32 << 20,
    };
    let small = mdp_json::parse_with_budget(text, small).map(|_| ());
    let file = mdp_json::parse(text).map_err(|e| e.to_string())?;
    small.map_err(|e| e.to_string())?;
    let mdp = &file.mdp;
    let Some(weights) = &file.true_weights else {
        return Ok(());
    };
    if mdp.n_states() * mdp.n_actions() > SOLVE_MAX_PAIRS
        || weights.len() != mdp.n_features()
        || weights.iter().any(|w| !w.is_finite())
    {
        return Ok(());
    }
    let params = SoftViParams::default().check().map_err(|e| e.to_string())?;
    let mut solver = SoftSolver::new(mdp, params);
    solver
        .solve(&mdp.reward(weights))
        .map_err(|e| format!("solving: {e}"))?;
    try_feature_expectation(mdp, solver.policy(), mdp.start(), file.horizon)
        .map_err(|e| format!("feature expectation: {e}"))?;
    Ok(())
}

fn urdf(text: &str) -> Result<(), String> {
    let chain = ilirl_robot::panda_chain_from_str(text).map(|chain| {
        let q: Vec<f64> = chain.limits().iter().map(|l| l.middle_rad()).collect();
        chain.tip_pose(&q).map(|_| ())
    });
    let scene = ilirl_sim::Scene::from_urdf_str(text, &ilirl_sim::SceneParams::default())
        .map_err(|e| e.to_string())
        .and_then(|mut scene| {
            let mut q = [0.0; ilirl_robot::DOF];
            for (q, l) in q.iter_mut().zip(scene.chain().limits()) {
                *q = l.middle_rad();
            }
            scene
                .set_initial_configuration(&q)
                .map_err(|e| format!("set_initial_configuration: {e}"))?;
            for _ in 0..3 {
                scene.step();
            }
            Ok(())
        });
    match chain {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(format!("tip_pose: {e}")),
        Err(e) => return Err(e.to_string()),
    }
    scene
}
