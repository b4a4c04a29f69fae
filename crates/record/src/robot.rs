//! The robot recordings in Rerun: the Panda from our URDF through Rerun's own URDF importer,
//! its joint transforms over the `sim_time` timeline, the ball and tray of every episode, the
//! table, cup and obstacle.
//!
//! Episodes are laid end to end on one `sim_time` clock (the same clock as the MCAP stamps,
//! counted from the first sample), so one robot replays the whole session while every episode
//! keeps its own entity (`episodes/demo-07`, `episodes/explore-03`) with its ball and its
//! static paths.

use anyhow::Context;
use nalgebra::Vector3;
use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, TimeSeriesView, Vertical};
use rerun::external::re_importer::UrdfTree;
use rerun::external::re_importer::external::urdf_rs;

use super::Recorder;
use ilirl_robot::episode::{EpisodeKind, Sample, Session};
use ilirl_robot::{PANDA_JOINTS, Workspace};

/// Robot transforms are logged every this many recorded samples (60 Hz / 2 = 30 Hz): smooth
/// playback at half the file size.
const TRANSFORM_EVERY: usize = 2;

/// The robot's base frame `base` where the world is (the entity root's implicit frame): the
/// base stands at the origin.
fn anchor(base: &str) -> rerun::Transform3D {
    rerun::Transform3D::update_fields()
        .with_translation([0.0, 0.0, 0.0])
        .with_quaternion(rerun::Quaternion::IDENTITY)
        .with_parent_frame("tf#/")
        .with_child_frame(base.to_string())
}

/// The arm's joints of Rerun's URDF tree, in chain order.
fn panda_joints(tree: &UrdfTree) -> anyhow::Result<Vec<urdf_rs::Joint>> {
    PANDA_JOINTS
        .iter()
        .map(|name| {
            tree.get_joint_by_name(name)
                .cloned()
                .with_context(|| format!("the URDF has no joint {name}"))
        })
        .collect()
}

/// One sample of a replayed robot: the ball under `{owner}/ball` and, every
/// [`TRANSFORM_EVERY`] samples (`k`), the arm's joint transforms on `transforms`.
fn log_pose(
    s: &rerun::RecordingStream,
    owner: &str,
    transforms: &str,
    tree: &UrdfTree,
    joints: &[urdf_rs::Joint],
    k: usize,
    x: &Sample,
) -> anyhow::Result<()> {
    let p = x.ball.translation.vector;
    s.log(
        format!("{owner}/ball"),
        &rerun::Points3D::new([(p.x as f32, p.y as f32, p.z as f32)])
            .with_radii([0.02])
            .with_colors([rerun::Color::from_rgb(250, 250, 250)]),
    )?;
    if k.is_multiple_of(TRANSFORM_EVERY) {
        for (joint, &q) in joints.iter().zip(&x.q_rad) {
            s.log(transforms, &tree.compute_joint_transform(joint, q, false)?)?;
        }
    }
    Ok(())
}

/// Entity path of an episode.
fn episode_path(kind: EpisodeKind, id: u32) -> String {
    match kind {
        EpisodeKind::Demonstration => format!("episodes/demo-{id:02}"),
        EpisodeKind::Exploration => format!("episodes/explore-{id:02}"),
    }
}

/// The layout: the 3D scene beside the joint angles and tray tilt.
pub fn blueprint() -> Blueprint {
    Blueprint::new(Horizontal::new(vec![
        // The importer logs visual and collision geometry under separate roots; the
        // collision capsules hide the visuals, so the view leaves them out (the entity tree
        // still has them).
        Spatial3DView::new("robot")
            .with_origin("/")
            .with_contents(["+ /**", "- /panda_spoon/collision_geometries/**"])
            .into(),
        Vertical::new(vec![
            TimeSeriesView::new("joint angles (rad)")
                .with_origin("joints")
                .into(),
            TimeSeriesView::new("tray tilt (deg)")
                .with_origin("tray")
                .into(),
        ])
        .into(),
    ]))
}

/// Where the episodes sit on the shared clock: start offset of each, seconds.
fn episode_offsets(session: &Session, gap_secs: f64) -> Vec<f64> {
    let mut t = 0.0;
    session
        .episodes
        .iter()
        .map(|e| {
            let start = t;
            t += e.samples.last().map_or(0.0, |s| s.t_secs) + gap_secs;
            start
        })
        .collect()
}

/// Log the static scene: table, cup, obstacle (`SceneParams::workspace` of the simulator).
pub fn log_scene(rec: &Recorder, scene: &Workspace) -> anyhow::Result<()> {
    let s = rec.stream();
    s.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    s.log_static(
        "scene/table",
        &rerun::Boxes3D::from_centers_and_half_sizes([(0.35, 0.0, -0.01)], [(0.6, 0.8, 0.01)])
            .with_colors([rerun::Color::from_rgb(150, 120, 90)])
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    let [ox, oy, oz] = scene.obstacle_center_m.map(|v| v as f32);
    let [hx, hy, hz] = scene.obstacle_half_extents_m.map(|v| v as f32);
    s.log_static(
        "scene/obstacle",
        &rerun::Boxes3D::from_centers_and_half_sizes([(ox, oy, oz)], [(hx, hy, hz)])
            .with_colors([rerun::Color::from_rgb(200, 60, 60)])
            .with_fill_mode(rerun::FillMode::Solid),
    )?;
    let c = Vector3::from(scene.cup_floor_center_m);
    let r = scene.cup_inner_radius_m;
    let h = scene.cup_height_m;
    // The cup as its floor and rim circles plus a few staves (see-through, so the ball shows).
    let circle = |z: f64| -> Vec<[f32; 3]> {
        (0..=32)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * i as f64 / 32.0;
                [
                    (c.x + r * a.cos()) as f32,
                    (c.y + r * a.sin()) as f32,
                    (c.z + z) as f32,
                ]
            })
            .collect()
    };
    let mut strips = vec![circle(0.0), circle(h)];
    for i in 0..8 {
        let a = 2.0 * std::f64::consts::PI * i as f64 / 8.0;
        let (x, y) = ((c.x + r * a.cos()) as f32, (c.y + r * a.sin()) as f32);
        strips.push(vec![[x, y, c.z as f32], [x, y, (c.z + h) as f32]]);
    }
    s.log_static(
        "scene/cup",
        &rerun::LineStrips3D::new(strips)
            .with_colors([rerun::Color::from_rgb(60, 120, 220)])
            .with_radii([0.003]),
    )?;
    Ok(())
}

/// Log the robot model (Rerun's URDF importer on our URDF text), then every episode: joint
/// transforms, joint angles, tray tilt and ball over `sim_time`, and each episode's ball and
/// tray paths as static strips.
pub fn log_session(
    rec: &Recorder,
    urdf_text: &str,
    session: &Session,
    gap_secs: f64,
) -> anyhow::Result<()> {
    let s = rec.stream();
    s.log_file_from_contents(
        "panda_spoon.urdf",
        std::borrow::Cow::Borrowed(urdf_text.as_bytes()),
        None,
        true,
    )
    .context("logging the URDF with Rerun's importer")?;
    s.log_static("transforms/world", &anchor(ilirl_robot::BASE_LINK))?;
    let robot = urdf_rs::read_from_string(urdf_text).context("parsing the URDF for Rerun")?;
    let tree = UrdfTree::new(robot, None, None).context("building Rerun's URDF tree")?;
    let joints = panda_joints(&tree)?;
    for (k, name) in PANDA_JOINTS.iter().enumerate() {
        let [r, g, b] = super::colour::sequential(k as f64 / (PANDA_JOINTS.len() - 1) as f64);
        s.log_static(
            format!("joints/{name}"),
            &rerun::SeriesLines::new()
                .with_colors([rerun::Color::from_rgb(r, g, b)])
                .with_names([*name]),
        )?;
    }
    let offsets = episode_offsets(session, gap_secs);
    for (e, &t0) in session.episodes.iter().zip(&offsets) {
        let path = episode_path(e.kind, e.id);
        let colour = match (e.kind, e.ball_in_cup) {
            (EpisodeKind::Exploration, _) => rerun::Color::from_rgb(150, 150, 150),
            (EpisodeKind::Demonstration, true) => rerun::Color::from_rgb(40, 170, 80),
            (EpisodeKind::Demonstration, false) => rerun::Color::from_rgb(220, 50, 50),
        };
        let ball_path: Vec<[f32; 3]> = e
            .samples
            .iter()
            .map(|x| {
                let p = x.ball.translation.vector;
                [p.x as f32, p.y as f32, p.z as f32]
            })
            .collect();
        s.log_static(
            format!("{path}/ball_path"),
            &rerun::LineStrips3D::new([ball_path])
                .with_colors([colour])
                .with_radii([0.002]),
        )?;
        let route = e.route.map_or("exploration", |r| r.as_str());
        s.log_static(
            format!("{path}/info"),
            &rerun::TextDocument::new(format!(
                "{path}: {route}; ball in cup: {}; dropped in transit: {}; largest transit tilt {:.2} deg; {} samples",
                e.ball_in_cup,
                e.dropped_in_transit,
                e.max_transit_tilt_deg,
                e.samples.len()
            )),
        )?;
        for (k, x) in e.samples.iter().enumerate() {
            s.set_duration_secs("sim_time", t0 + x.t_secs);
            log_pose(s, &path, "transforms", &tree, &joints, k, x)?;
        }
        // Joint angles and tilt as columns: one call per series instead of one per sample.
        let times = rerun::TimeColumn::new_duration_secs(
            "sim_time",
            e.samples.iter().map(|x| t0 + x.t_secs),
        );
        let series = |path: String, values: Vec<f64>| -> anyhow::Result<()> {
            s.send_columns(
                path,
                [times.clone()],
                rerun::Scalars::new(values).columns_of_unit_batches()?,
            )?;
            Ok(())
        };
        series(
            "tray/tilt_deg".into(),
            e.samples.iter().map(|x| x.tilt_deg).collect(),
        )?;
        for (j, name) in PANDA_JOINTS.iter().enumerate() {
            series(
                format!("joints/{name}"),
                e.samples.iter().map(|x| x.q_rad[j]).collect(),
            )?;
        }
        // The ball disappears between episodes.
        s.set_duration_secs(
            "sim_time",
            t0 + e.samples.last().map_or(0.0, |x| x.t_secs) + 0.5 * gap_secs,
        );
        s.log(format!("{path}/ball"), &rerun::Clear::flat())?;
    }
    Ok(())
}

/// The discretised state space as seen from the tray (plain data; `robot_experiment::rerun_log` computes it).
#[derive(Debug, Clone)]
pub struct StateView {
    /// Tray centre of each component's mean configuration (forward kinematics), metres.
    pub tray_positions: Vec<[f64; 3]>,
    /// Covariance of the tray position (the joint covariance pushed through the kinematics'
    /// Jacobian), m^2.
    pub tray_covariances: Vec<[[f64; 3]; 3]>,
    /// Adjacent pairs (i < j).
    pub adjacent: Vec<(usize, usize)>,
    /// The teacher's reward per state.
    pub reward: Vec<f64>,
    pub goal: usize,
    /// Tray paths of the demonstrations, with their episode ids.
    pub demo_paths: Vec<(u32, Vec<[f64; 3]>)>,
    /// Teachers' orders of the demonstrations (indices into `demo_paths`), by strategy name.
    pub curricula: Vec<(String, Vec<usize>)>,
}

/// The robot-scene tab: GMM ellipsoids, adjacency, reward, curricula (and the rollouts
/// under `rollouts/`) in 3D, beside the per-state reward bars.
pub fn states_tab() -> rerun::blueprint::ContainerLike {
    Horizontal::new(vec![
        Spatial3DView::new(
            "GMM states at the tray (colour: teacher's reward), adjacency, rollouts",
        )
        .with_origin("/")
        .with_contents([
            "+ /scene/**",
            "+ /gmm/**",
            "+ /rollouts/**",
            "+ /panda_spoon/visual_geometries/**",
            "+ /transforms/**",
            "+ /tf_static/**",
        ])
        .into(),
        Vertical::new(vec![
            Spatial3DView::new("R-CIRL order: demonstrations' tray paths (bright = given early)")
                .with_origin("/")
                .with_contents(["+ /scene/**", "+ /curricula/r-cirl/**"])
                .into(),
            Spatial3DView::new("P-CIRL order")
                .with_origin("/")
                .with_contents(["+ /scene/**", "+ /curricula/p-cirl/**"])
                .into(),
            TimeSeriesView::new("expected reward <w*, mu_pi_w> (mean over seeds)")
                .with_origin("/robot/expected_reward")
                .into(),
        ])
        .into(),
    ])
    .with_column_shares([1.4, 1.0])
    .with_name("robot: states and rollouts")
    .into()
}

fn ellipsoid(cov: &[[f64; 3]; 3]) -> ([f32; 3], rerun::Quaternion) {
    let m = nalgebra::Matrix3::from_fn(|i, j| cov[i][j]);
    let eig = nalgebra::SymmetricEigen::new(m);
    let mut r = eig.eigenvectors;
    if r.determinant() < 0.0 {
        r.column_mut(2).neg_mut();
    }
    let q = nalgebra::UnitQuaternion::from_matrix(&r);
    // One standard deviation, with a 5 mm floor so flat components stay visible.
    let half = eig.eigenvalues.map(|l| l.max(0.0).sqrt().max(0.005) as f32);
    (
        [half[0], half[1], half[2]],
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
}

/// Log the state space and the curricula (static).
pub fn log_states(rec: &Recorder, v: &StateView) -> anyhow::Result<()> {
    let s = rec.stream();
    // The softmax reward spans orders of magnitude: colour by its logarithm.
    let logs: Vec<f64> = v.reward.iter().map(|r| r.max(1e-300).ln()).collect();
    let (lo, hi) = logs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let colours: Vec<rerun::Color> = logs
        .iter()
        .map(|&l| {
            let t = if hi > lo { (l - lo) / (hi - lo) } else { 1.0 };
            let [a, b, c] = super::colour::sequential(0.25 + 0.75 * t);
            rerun::Color::from_unmultiplied_rgba(a, b, c, 110)
        })
        .collect();
    let centres: Vec<[f32; 3]> = v
        .tray_positions
        .iter()
        .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    let (halves, quats): (Vec<[f32; 3]>, Vec<rerun::Quaternion>) =
        v.tray_covariances.iter().map(ellipsoid).unzip();
    let labels: Vec<String> = v
        .reward
        .iter()
        .enumerate()
        .map(|(i, r)| {
            if i == v.goal {
                format!("s{i} (goal) r={r:.3}")
            } else {
                format!("s{i} r={r:.3}")
            }
        })
        .collect();
    s.log_static(
        "gmm/components",
        &rerun::Ellipsoids3D::from_centers_and_half_sizes(centres.clone(), halves)
            .with_quaternions(quats)
            .with_colors(colours)
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels(labels)
            .with_show_labels(false),
    )?;
    let edges: Vec<Vec<[f32; 3]>> = v
        .adjacent
        .iter()
        .map(|&(i, j)| vec![centres[i], centres[j]])
        .collect();
    s.log_static(
        "gmm/adjacency",
        &rerun::LineStrips3D::new(edges)
            .with_colors([rerun::Color::from_unmultiplied_rgba(90, 90, 90, 120)])
            .with_radii([0.001]),
    )?;
    s.log_static(
        "gmm/goal",
        &rerun::Points3D::new([centres[v.goal]])
            .with_radii([0.015])
            .with_colors([rerun::Color::from_rgb(255, 215, 0)])
            .with_labels(["goal"]),
    )?;
    for (name, order) in &v.curricula {
        let n = order.len().max(2) - 1;
        let mut strips = Vec::new();
        let mut colours = Vec::new();
        let mut labels = Vec::new();
        for (rank, &i) in order.iter().enumerate() {
            let Some((id, path)) = v.demo_paths.get(i) else {
                continue;
            };
            strips.push(
                path.iter()
                    .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
                    .collect::<Vec<_>>(),
            );
            let [a, b, c] = super::colour::sequential(1.0 - rank as f64 / n as f64);
            colours.push(rerun::Color::from_rgb(a, b, c));
            labels.push(format!("#{} demo {id}", rank + 1));
        }
        s.log_static(
            format!("curricula/{name}"),
            &rerun::LineStrips3D::new(strips)
                .with_colors(colours)
                .with_labels(labels)
                .with_show_labels(false)
                .with_radii([0.0015]),
        )?;
    }
    Ok(())
}

/// Rollouts to show side by side: `(segment label, curriculum rollout, anticurriculum
/// rollout)`; each segment starts when the longer of the previous pair has ended.
pub struct RolloutPairs<'a> {
    pub segments: Vec<(String, &'a [Sample], &'a [Sample])>,
}

/// The rollouts tab: the two robots side by side.
pub fn rollouts_tab(left: &str, right: &str) -> rerun::blueprint::ContainerLike {
    let view = |side: &str, title: &str| {
        Spatial3DView::new(title.to_string())
            .with_origin("/")
            .with_contents([
                "+ /scene/**".to_string(),
                format!("+ /rollouts/{side}/**"),
                format!("- /rollouts/{side}/panda_spoon/collision_geometries/**"),
            ])
    };
    Vertical::new(vec![
        Horizontal::new(vec![
            view("left", &format!("{left} (curriculum)")).into(),
            view("right", &format!("{right} (anticurriculum)")).into(),
        ])
        .into(),
        rerun::blueprint::TextDocumentView::new("rollout outcomes")
            .with_origin("/rollouts/outcomes")
            .into(),
    ])
    .with_row_shares([4.0, 1.0])
    .with_name("robot: curriculum vs anticurriculum rollouts")
    .into()
}

/// Log two robots from the URDF (Rerun's importer, frame-prefixed so they move
/// independently) replaying the rollout pairs on the `rollout_time` timeline, with their balls.
pub fn log_rollout_pairs(
    rec: &Recorder,
    urdf_text: &str,
    pairs: &RolloutPairs,
    outcomes_markdown: &str,
) -> anyhow::Result<()> {
    let s = rec.stream();
    s.log_static(
        "rollouts/outcomes",
        &rerun::TextDocument::from_markdown(outcomes_markdown),
    )?;
    let robot = urdf_rs::read_from_string(urdf_text).context("parsing the URDF for Rerun")?;
    let mut trees = Vec::new();
    for side in ["left", "right"] {
        let prefix = format!("rollouts/{side}");
        let root = rerun::EntityPath::from(prefix.as_str());
        let tree = UrdfTree::new(robot.clone(), None, Some(root))
            .context("building Rerun's URDF tree")?
            .with_frame_prefix(format!("{side}/"))
            .with_static_transform_entity(format!("{prefix}/tf_static"));
        tree.emit(&mut |chunk| s.send_chunk(chunk), &Default::default(), true)?;
        s.log_static(
            format!("{prefix}/world"),
            &anchor(&format!("{side}/{}", ilirl_robot::BASE_LINK)),
        )?;
        let joints = panda_joints(&tree)?;
        trees.push((side, prefix, tree, joints));
    }
    let mut t0 = 0.0;
    for (label, left, right) in &pairs.segments {
        let mut longest: f64 = 0.0;
        for ((_, prefix, tree, joints), samples) in trees.iter().zip([left, right]) {
            for (k, x) in samples.iter().enumerate() {
                s.set_duration_secs("rollout_time", t0 + x.t_secs);
                log_pose(
                    s,
                    prefix,
                    &format!("{prefix}/transforms"),
                    tree,
                    joints,
                    k,
                    x,
                )?;
            }
            longest = longest.max(samples.last().map_or(0.0, |x| x.t_secs));
            s.set_duration_secs("rollout_time", t0);
            s.log(
                format!("{prefix}/segment"),
                &rerun::TextLog::new(label.clone()),
            )?;
        }
        t0 += longest + 1.0;
    }
    Ok(())
}

/// The expected true reward of each strategy's learner per step (mean over seeds) and the
/// demonstrations' own, under `robot/expected_reward`.
pub fn log_expected_reward(
    rec: &Recorder,
    demonstrations: f64,
    curves: &[(String, Vec<f64>)],
) -> anyhow::Result<()> {
    for (name, values) in curves {
        let path = format!("robot/expected_reward/{name}");
        rec.style(&path, name, super::colour::strategy(name), 2.0)?;
        rec.series(&path, values)?;
    }
    let n = curves.iter().map(|(_, v)| v.len()).max().unwrap_or(1);
    let path = "robot/expected_reward/demonstrations";
    rec.style(path, "demonstrations", [120, 120, 120], 2.0)?;
    rec.series(path, &vec![demonstrations; n])
}
