//! `ilirl simulate`: the scripted demonstrator and the free-recording phase in the simulator.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use crate::robot_experiment::demos::{self, SessionSummary};
use anyhow::Context;
use ilirl_sim::SceneParams;
use ilirl_sim::demo::{DemoParams, EpisodeKind, Session, record_session_with};

/// Simulate the robot experiment's recordings: exploration episodes (spoon horizontal, no
/// task) and scripted demonstrations that carry the ball around the obstacle and tip it into
/// the cup. Prints the outcome counts.
///
/// Example: ilirl simulate --demos 33 --seed 0 --out recordings/panda_demos.mcap
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Number of demonstrations, 0 to 10000.
    #[arg(long, default_value_t = 33)]
    demos: usize,
    /// Number of exploration episodes (the free-recording phase), 0 to 10000; with
    /// --demos, at least one episode in all.
    #[arg(long, default_value_t = 12)]
    explorations: usize,
    /// Run seed: decides every start pose, route and exploration path.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads, 1 to 1024 (default: all cores); results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Where to write the MCAP recording (ROS 2 profile).
    #[arg(long, default_value = "recordings/panda_demos.mcap")]
    out: PathBuf,
    /// The robot's URDF (default: the embedded urdf/panda_spoon.urdf); it must describe the
    /// Panda chain panda_link0..panda_link8 with panda_joint1..7 and the spoon_bowl_center frame.
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Also write the outcome counts as JSON.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Also write a Rerun recording of the session (robot from the URDF, ball, scene).
    #[arg(long)]
    rrd: Option<PathBuf>,
}

impl SimulateArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let params = self.params()?;
        let pool = super::Pool::new(self.threads)?;
        super::check_outputs(&[
            Some(self.out.as_path()),
            self.summary.as_deref(),
            self.rrd.as_deref(),
        ])?;
        let scene = SceneParams::default();
        let start = Instant::now();
        let urdf = self.urdf_text()?;
        let session = pool
            .install(|| record_session_with(&urdf, &scene, &params, self.seed))
            .with_context(|| match &self.urdf {
                Some(path) => format!("URDF file {}", path.display()),
                None => "the embedded URDF".to_string(),
            })?;
        let wall_secs = start.elapsed().as_secs_f64();
        print_counts(&session, wall_secs)?;
        print_failures(&session)?;
        if let Some(path) = &self.summary {
            let summary = SessionSummary::new(&session, self.seed);
            ilirl_io::atomic::write_bytes(path, &serde_json::to_vec_pretty(&summary)?)?;
        }
        let t = Instant::now();
        demos::write_mcap(&self.out, &session, self.seed)?;
        outln!(
            "wrote {} ({} bytes) in {:.1} s",
            self.out.display(),
            std::fs::metadata(&self.out).map_or(0, |m| m.len()),
            t.elapsed().as_secs_f64()
        )?;
        if let Some(path) = &self.rrd {
            let t = Instant::now();
            demos::write_rrd(
                path,
                &urdf,
                &session,
                &scene,
                self.seed,
                &self.command_line(),
            )?;
            outln!(
                "wrote {} in {:.1} s; open it with: rerun {}",
                path.display(),
                t.elapsed().as_secs_f64(),
                path.display()
            )?;
        }
        Ok(())
    }

    /// The demonstrator's settings, checked; errors name the flag.
    fn params(&self) -> anyhow::Result<DemoParams> {
        if self.demos == 0 && self.explorations == 0 {
            anyhow::bail!("--demos and --explorations are both 0: nothing to simulate");
        }
        let params = DemoParams {
            demos: self.demos,
            explorations: self.explorations,
            ..DemoParams::default()
        };
        crate::robot_experiment::pipeline::check_demo(&params)?;
        Ok(params)
    }

    /// The URDF's text: `--urdf`'s file, or the embedded one.
    fn urdf_text(&self) -> anyhow::Result<String> {
        Ok(match &self.urdf {
            Some(path) => std::fs::read_to_string(path)
                .with_context(|| format!("reading URDF file {}", path.display()))?,
            None => ilirl_robot::PANDA_SPOON_URDF.to_string(),
        })
    }

    fn command_line(&self) -> String {
        let mut c = format!(
            "ilirl simulate --demos {} --explorations {} --seed {} --out {}",
            self.demos,
            self.explorations,
            self.seed,
            self.out.display()
        );
        if let Some(p) = &self.summary {
            c.push_str(&format!(" --summary {}", p.display()));
        }
        if let Some(p) = &self.rrd {
            c.push_str(&format!(" --rrd {}", p.display()));
        }
        c
    }
}

/// The session's outcome counts: what was simulated, and how the demonstrations went.
fn print_counts(session: &Session, wall_secs: f64) -> anyhow::Result<()> {
    let c = session.counts();
    outln!(
        "simulated {} explorations and {} demonstrations: {:.0} s of robot time in {:.1} s \
         ({} samples)",
        c.explorations,
        c.demonstrations,
        demos::simulated_secs(session),
        wall_secs,
        c.samples
    )?;
    outln!(
        "ball in cup: {}/{} demonstrations; dropped in transit: {}; out of joint limits: {}; \
         transit tilt >= 10 deg: {} (largest {:.2} deg); smallest planned clearance {:.3} m; \
         largest tracking error {:.4} rad; plans redone because the arm could not follow: {}",
        c.in_cup,
        c.demonstrations,
        c.dropped_in_transit,
        c.out_of_limits,
        c.tilted_over_10_deg,
        c.max_transit_tilt_deg,
        c.min_clearance_m,
        c.max_tracking_error_rad,
        c.replans
    )
}

/// One line per demonstration that missed the cup or dropped the ball, and per exploration
/// that dropped it.
fn print_failures(session: &Session) -> anyhow::Result<()> {
    for e in session.demonstrations() {
        if !e.ball_in_cup || e.dropped_in_transit {
            let last = e.samples.last().map(|s| s.ball.translation.vector);
            outln!(
                "  demonstration {} ({}): in cup {}, dropped {}, ball at {:?}",
                e.id,
                e.route.map_or("-", |r| r.as_str()),
                e.ball_in_cup,
                e.dropped_in_transit,
                last.map(|p| [p.x, p.y, p.z])
            )?;
        }
    }
    for e in session
        .episodes
        .iter()
        .filter(|e| e.kind == EpisodeKind::Exploration)
    {
        if e.dropped_in_transit {
            outln!("  exploration {} dropped the ball", e.id)?;
        }
    }
    Ok(())
}
