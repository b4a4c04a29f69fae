//! The claims atlas of a sweep as a recording: a heatmap per claim (a tile per cell, rows = the
//! values of the axes other than the environment, columns = the environments; colour = the
//! effect, outline and mark = the verdict), all claims side by side in an overview, every
//! cell's mean feature-error curve per strategy, the Markdown atlas, and a blueprint with a tab
//! for each.
//!
//! Takes plain data ([`AtlasRecord`]); must not import `ilirl` (the sweep pipeline converts
//! its results). Written through [`Recorder`], so the file is atomic and carries the integrity
//! chunk `ilirl check` verifies.
//!
//! Rerun has no labelled heatmap, so one is drawn in a 2D view: an image with a pixel per
//! tile, scaled to the tile size; box outlines (thick and dark where significant); labels on
//! points without a dot for the tiles' ratios, the row and column names and the colour scale.
//! The geometry is laid out in the pixels of a nominal view, so that the labels, which keep
//! their size when the viewer scales the scene, fit their tiles at about that size; where they
//! would not (the overview), tiles carry colours and outlines only.
//!
//! Entity paths (every part sanitised by `entity_part`):
//! - `atlas/<claim>/...`: a claim's heatmap (`tiles/0`, `outlines`, `significant`, `values`,
//!   `rows`, `columns`, `scale`, `scale_labels`, `frame`); `overview/...`: every claim's;
//! - `claims/<claim>/<cell>/{ratio,p_holm,holds}`: the numbers behind each tile, at step 0;
//! - `cells/<cell>/feature_error/<strategy>`: the cell's mean curve over the `step` timeline;
//! - `legend` and `tables`: the reading guide and the Markdown atlas.
//!
//! `<cell>` is the cell's axis values joined by `_` (`hanoi_minibatch_sgd`; `all` when nothing
//! is swept), with `-2`, `-3`, ... appended should sanitising make two alike.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use anyhow::bail;
use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial2DView, Tabs, TextDocumentView, TimePanel,
    TimeSeriesView,
};
use rerun::components::Radius;
use rerun::external::arrow::array::{ArrayRef, StringArray};

use crate::colour;
use crate::log::Recorder;

/// The direction a claim asserts for its ratio.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Claimed {
    /// The claimed-better strategy's error is lower (ratio < 1): `r-cirl < random`.
    Lower,
    /// The claimed-worse strategy's error is higher (ratio > 1): `anti-r worst`.
    Higher,
}

/// What the test of a claim in one cell concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The claimed direction, significant after Holm's correction (✓).
    Holds,
    /// Significant after Holm's correction, but the other way (✗).
    Opposite,
    /// Not significant (·).
    Inconclusive,
}

/// One claim tested in one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimTile {
    /// Index into [`AtlasRecord::cells`].
    pub cell: usize,
    /// Mean final feature error of the claimed-better (or claimed-worse) strategy over the
    /// other's.
    pub ratio: f64,
    /// The paired test's p after Holm's correction over the sweep.
    pub p_holm: f64,
    pub verdict: Verdict,
}

/// One claim over the sweep: a heatmap.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimRecord {
    /// `r-cirl < random`, `spirl-0.01 < batch (same steps)`, ...
    pub name: String,
    /// The direction it asserts, in every cell.
    pub claimed: Claimed,
    /// The cells where it was tested (any order; a cell without a tile shows as untested).
    pub tiles: Vec<ClaimTile>,
}

/// One strategy's mean feature-expectation error over seeds, steps 0..=T.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveRecord<'a> {
    pub strategy: String,
    pub feature_error_mean: &'a [f64],
}

/// One cell of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasCell<'a> {
    /// The cell's full name, `env=hanoi optimizer=sgd`.
    pub name: String,
    /// Its swept axes' values in axis order: its entity name.
    pub values: Vec<String>,
    /// Index into [`AtlasRecord::rows`].
    pub row: usize,
    /// Index into [`AtlasRecord::columns`].
    pub column: usize,
    pub curves: Vec<CurveRecord<'a>>,
}

/// Everything the atlas recording shows.
#[derive(Debug, Clone, PartialEq)]
pub struct AtlasRecord<'a> {
    /// Derived from the spec and its seed, so that reruns are comparable.
    pub recording_id: String,
    /// The recording's name in the viewer.
    pub title: String,
    pub seed: u64,
    /// The spec as JSON, for the recording properties.
    pub config_json: String,
    /// The swept axes and their values, in the cells' order.
    pub axes: Vec<(String, Vec<String>)>,
    /// What the row labels list: the non-environment axes' names, `learner_start · optimizer`.
    pub row_header: String,
    /// Row labels: those axes' values, `minibatch · sgd`.
    pub rows: Vec<String>,
    /// Column labels: the environments.
    pub columns: Vec<String>,
    pub cells: Vec<AtlasCell<'a>>,
    /// In the order the heatmaps are shown.
    pub claims: Vec<ClaimRecord>,
    /// The Markdown atlas (the same tables the command prints).
    pub tables_markdown: String,
}

/// The view a heatmap is laid out for, in pixels: one scene unit is one pixel there, and the
/// viewer scales the whole to the view it gets (labels keep their size).
const VIEW_PX: (f64, f64) = (700.0, 540.0);
/// Width of a label character, a label's padding, the height of a one-line label band and of
/// a wrapped title line, in pixels.
const CHAR_PX: f64 = 7.5;
const LABEL_PAD_PX: f64 = 16.0;
const LINE_PX: f64 = 26.0;
const TITLE_LINE_PX: f64 = 18.0;
/// Tile sizes are kept within these bounds (pixels).
const TILE_W_PX: (f64, f64) = (24.0, 140.0);
const TILE_H_PX: (f64, f64) = (12.0, 44.0);
/// Gap between the column groups of the overview and above the colour scale, and the scale's
/// swatch height.
const GAP_PX: f64 = 14.0;
const SWATCH_H_PX: f64 = 26.0;
/// Ratios at which the colour scale saturates, and the ones its swatches show.
const SATURATION_RATIO: f64 = 4.0;
const SCALE_RATIOS: [f64; 5] = [0.25, 0.5, 1.0, 2.0, 4.0];
/// The overview's swatches, in the same order (claimed-lower orientation): for the claim or
/// against it, by that factor.
const SCALE_WORDS: [&str; 5] = ["4× for", "2×", "even", "2×", "4× against"];
/// With more cells than this, the curves tab shows a view per environment instead of a view
/// per cell.
const MAX_CELL_VIEWS: usize = 16;

const UNTESTED_RGB: [u8; 3] = [150, 150, 155];
/// Label text: mid-tones, legible on the light and the dark theme's label backgrounds.
const TEXT_RGB: [u8; 3] = [120, 120, 120];
const HOLDS_TEXT_RGB: [u8; 3] = [45, 110, 225];
const OPPOSITE_TEXT_RGB: [u8; 3] = [215, 50, 50];
const UNDEFINED_RGB: [u8; 3] = [105, 105, 105];
const THIN_OUTLINE_RGB: [u8; 3] = [70, 70, 75];
const SIGNIFICANT_OUTLINE_RGB: [u8; 3] = [10, 10, 10];
const FRAME_RGB: [u8; 3] = [128, 128, 128];

/// `s` as one entity path part: ASCII letters, digits, `-` and `.` kept, `<` and `>` spelled
/// `lt` and `gt`, anything else a single `_`; never empty and never starting with `_` or `.`
/// (rerun reserves `__`).
fn entity_part(s: &str) -> String {
    let spelled = s.replace('<', " lt ").replace('>', " gt ");
    let mut out = String::with_capacity(spelled.len());
    for c in spelled.chars() {
        if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
            out.push(c);
        } else if !out.is_empty() && !out.ends_with('_') {
            out.push('_');
        }
    }
    let trimmed = out.trim_end_matches('_');
    match trimmed.chars().next() {
        None => "x".to_string(),
        Some('.') => format!("v{trimmed}"),
        Some(_) => trimmed.to_string(),
    }
}

/// `names` made unique in order: a repeat gets `-2`, `-3`, ...
fn unique(names: Vec<String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(names.len());
    for name in names {
        let mut candidate = name.clone();
        let mut k = 2;
        while out.contains(&candidate) {
            candidate = format!("{name}-{k}");
            k += 1;
        }
        out.push(candidate);
    }
    out
}

/// The entity name of every cell, in order.
fn cell_keys(cells: &[AtlasCell]) -> Vec<String> {
    unique(
        cells
            .iter()
            .map(|c| {
                if c.values.is_empty() {
                    "all".to_string()
                } else {
                    c.values
                        .iter()
                        .map(|v| entity_part(v))
                        .collect::<Vec<_>>()
                        .join("_")
                }
            })
            .collect(),
    )
}

/// The entity name of every claim, in order.
fn claim_keys(claims: &[ClaimRecord]) -> Vec<String> {
    unique(claims.iter().map(|c| entity_part(&c.name)).collect())
}

/// The tile colour: the log-ratio oriented so that the claim's direction is blue and the
/// opposite red, full colour at [`SATURATION_RATIO`]; grey when the ratio is undefined.
fn effect_rgb(ratio: f64, claimed: Claimed) -> [u8; 3] {
    if !(ratio.is_finite() && ratio > 0.0) {
        return UNDEFINED_RGB;
    }
    let towards_claim = match claimed {
        Claimed::Lower => ratio.ln(),
        Claimed::Higher => -ratio.ln(),
    };
    // `diverging` is blue for negative values.
    colour::diverging(towards_claim, SATURATION_RATIO.ln())
}

impl Verdict {
    /// The verdict's mark in tables and on tiles: ✓, ✗ or ·.
    pub fn mark(self) -> &'static str {
        match self {
            Verdict::Holds => "✓",
            Verdict::Opposite => "✗",
            Verdict::Inconclusive => "·",
        }
    }
}

/// A ratio in three significant digits or so: `0.61`, `12.3`, `140`.
fn ratio_text(r: f64) -> String {
    if r.is_nan() {
        "n/a".into()
    } else if r.is_infinite() {
        if r > 0.0 { "∞".into() } else { "-∞".into() }
    } else if r.abs() < 10.0 {
        format!("{r:.2}")
    } else if r.abs() < 100.0 {
        format!("{r:.1}")
    } else {
        format!("{r:.0}")
    }
}

fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

/// Pixels a one-line label of `text` takes.
fn text_px(text: &str) -> f64 {
    text.chars().count() as f64 * CHAR_PX + LABEL_PAD_PX
}

/// Where to anchor the label of a band `[top, top + height]` so that it sits in its middle:
/// the viewer writes a label 5 pixels below its anchor, centred, about 16 pixels tall.
fn anchor_y(top: f64, height: f64) -> f32 {
    (top + height / 2.0 - 13.0) as f32
}

/// Counts of the verdicts of one claim: (holds, opposite, inconclusive).
fn counts(claim: &ClaimRecord) -> (usize, usize, usize) {
    claim
        .tiles
        .iter()
        .fold((0, 0, 0), |(h, o, i), t| match t.verdict {
            Verdict::Holds => (h + 1, o, i),
            Verdict::Opposite => (h, o + 1, i),
            Verdict::Inconclusive => (h, o, i + 1),
        })
}

fn view_title(claim: &ClaimRecord) -> String {
    let (h, o, i) = counts(claim);
    format!("{}: ✓ {h}  ✗ {o}  · {i}", claim.name)
}

fn check_indices(atlas: &AtlasRecord) -> anyhow::Result<()> {
    for (i, c) in atlas.cells.iter().enumerate() {
        if c.row >= atlas.rows.len() || c.column >= atlas.columns.len() {
            bail!(
                "atlas cell {i} ({}) is at row {} and column {}, but there are {} rows and {} columns",
                c.name,
                c.row,
                c.column,
                atlas.rows.len(),
                atlas.columns.len()
            );
        }
    }
    for claim in &atlas.claims {
        if let Some(t) = claim.tiles.iter().find(|t| t.cell >= atlas.cells.len()) {
            bail!(
                "claim {:?} has a tile for cell {}, but there are {} cells",
                claim.name,
                t.cell,
                atlas.cells.len()
            );
        }
    }
    Ok(())
}

/// Write the atlas recording to `path` (atomically: a temporary file renamed into place by
/// [`Recorder::finish`]). Errors name the file.
pub fn write(path: &Path, atlas: &AtlasRecord) -> anyhow::Result<()> {
    check_indices(atlas)?;
    let cell_keys = cell_keys(&atlas.cells);
    let claim_keys = claim_keys(&atlas.claims);
    let recorder = Recorder::create(
        path,
        &atlas.recording_id,
        &atlas.title,
        blueprint(atlas, &cell_keys, &claim_keys),
    )?;
    recorder.log_properties("sweep", atlas.seed, &atlas.config_json)?;
    let mut axes = rerun::AnyValues::default();
    for (axis, values) in &atlas.axes {
        let Ok(field) = rerun::ComponentIdentifier::try_new(axis) else {
            continue;
        };
        let array: ArrayRef = Arc::new(StringArray::from(values.clone()));
        axes = axes.with_component_from_data(field, array);
    }
    recorder.stream().send_property("axes", &axes)?;
    recorder.log_tables(&atlas.tables_markdown)?;
    recorder.stream().log_static(
        "legend",
        &rerun::TextDocument::from_markdown(legend(atlas, &cell_keys)),
    )?;
    if atlas.claims.len() > 1 {
        let groups = atlas
            .claims
            .iter()
            .map(|c| group(atlas, c, Some(c.name.as_str())))
            .collect();
        let overview = Heatmap {
            rows: &atlas.rows,
            row_header: &atlas.row_header,
            groups,
            values_on_tiles: false,
            claimed: None,
        };
        log_heatmap(&recorder, &overview, "overview")?;
    }
    for (claim, key) in atlas.claims.iter().zip(&claim_keys) {
        let heatmap = Heatmap {
            rows: &atlas.rows,
            row_header: &atlas.row_header,
            groups: vec![group(atlas, claim, None)],
            values_on_tiles: true,
            claimed: Some(claim.claimed),
        };
        log_heatmap(&recorder, &heatmap, &format!("atlas/{key}"))?;
        for t in &claim.tiles {
            let Some(cell) = cell_keys.get(t.cell) else {
                continue;
            };
            let base = format!("claims/{key}/{cell}");
            let holds = if t.verdict == Verdict::Holds {
                1.0
            } else {
                0.0
            };
            recorder.series(&format!("{base}/ratio"), &[t.ratio])?;
            recorder.series(&format!("{base}/p_holm"), &[t.p_holm])?;
            recorder.series(&format!("{base}/holds"), &[holds])?;
        }
    }
    // Named by strategy alone: in a view of many cells the legend then has one entry per
    // strategy (the viewer merges equal names), and hovering a line shows its cell's path.
    for (cell, key) in atlas.cells.iter().zip(&cell_keys) {
        for curve in &cell.curves {
            let path = format!("cells/{key}/feature_error/{}", entity_part(&curve.strategy));
            recorder.style(
                &path,
                &curve.strategy,
                colour::strategy(&curve.strategy),
                2.0,
            )?;
            recorder.series(&path, curve.feature_error_mean)?;
        }
    }
    recorder.finish()
}

/// A grid of tiles to draw: column groups side by side (one per claim in the overview),
/// sharing the rows.
struct Heatmap<'a> {
    rows: &'a [String],
    row_header: &'a str,
    groups: Vec<Group<'a>>,
    /// The ratio and the mark on each tile (if they fit), or only colours and outlines.
    values_on_tiles: bool,
    /// The scale's swatches in ratios for this direction; `None`: in words.
    claimed: Option<Claimed>,
}

/// One claim's columns: a tile per row and column, row-major; `None` = not tested there.
struct Group<'a> {
    title: Option<&'a str>,
    /// The claim's direction, which the tiles' colours are oriented to.
    claimed: Claimed,
    columns: &'a [String],
    tiles: Vec<Option<&'a ClaimTile>>,
}

fn group<'a>(atlas: &'a AtlasRecord, claim: &'a ClaimRecord, title: Option<&'a str>) -> Group<'a> {
    let n_cols = atlas.columns.len();
    let mut tiles = vec![None; atlas.rows.len() * n_cols];
    for t in &claim.tiles {
        if let Some(cell) = atlas.cells.get(t.cell)
            && let Some(slot) = tiles.get_mut(cell.row * n_cols + cell.column)
        {
            *slot = Some(t);
        }
    }
    Group {
        title,
        claimed: claim.claimed,
        columns: &atlas.columns,
        tiles,
    }
}

/// What a tile of a claim in direction `claimed` shows: its colour, its label and the label's
/// colour.
fn tile_look(tile: Option<&ClaimTile>, claimed: Claimed) -> ([u8; 3], String, [u8; 3]) {
    match tile {
        None => (UNTESTED_RGB, "–".to_string(), TEXT_RGB),
        Some(t) => (
            effect_rgb(t.ratio, claimed),
            format!("{} {}", ratio_text(t.ratio), t.verdict.mark()),
            match t.verdict {
                Verdict::Holds => HOLDS_TEXT_RGB,
                Verdict::Opposite => OPPOSITE_TEXT_RGB,
                Verdict::Inconclusive => TEXT_RGB,
            },
        ),
    }
}

/// The geometry of a heatmap, in the pixels of [`VIEW_PX`].
struct Layout {
    label_w: f64,
    tile_w: f64,
    tile_h: f64,
    /// Height of the header above the tiles (group titles and column names).
    header_h: f64,
    /// Whether every column's name fits over its tile; if not, one line at the top of the
    /// header gives the columns' order instead.
    names_fit: bool,
    /// Left edge of each group, and the right edge of the last.
    group_x: Vec<f64>,
    grid_w: f64,
    show_values: bool,
}

fn layout(h: &Heatmap) -> Layout {
    let n_rows = h.rows.len().max(1) as f64;
    let n_cols: usize = h.groups.iter().map(|g| g.columns.len()).sum();
    let gaps = h.groups.len().saturating_sub(1) as f64 * GAP_PX;
    let label_w = h
        .rows
        .iter()
        .map(String::as_str)
        .chain([h.row_header, scale_name(h)])
        .map(text_px)
        .fold(0.0, f64::max);
    let (view_w, view_h) = VIEW_PX;
    let tile_w = ((view_w - label_w - gaps) / n_cols.max(1) as f64).clamp(TILE_W_PX.0, TILE_W_PX.1);
    let title_lines = h
        .groups
        .iter()
        .filter_map(|g| {
            let width = (g.columns.len() as f64 * tile_w - 4.0).max(60.0);
            // Words wrap, not letters: one line more than the letters need when it wraps.
            g.title.map(|t| {
                let lines = ((text_px(t) - LABEL_PAD_PX) / width).ceil();
                if lines > 1.0 { lines + 1.0 } else { lines }
            })
        })
        .fold(0.0, f64::max);
    let names_fit = h
        .groups
        .iter()
        .flat_map(|g| g.columns.iter())
        .all(|c| text_px(c) <= tile_w + 4.0);
    // The column names' line (or the order line) and the row header's, plus the titles.
    let title_h = if title_lines > 0.0 {
        title_lines * TITLE_LINE_PX + 10.0
    } else {
        0.0
    };
    let header_h = LINE_PX + title_h + if names_fit { 0.0 } else { LINE_PX };
    let tile_h =
        ((view_h - header_h - GAP_PX - SWATCH_H_PX) / n_rows).clamp(TILE_H_PX.0, TILE_H_PX.1);
    let widest = h
        .groups
        .iter()
        .flat_map(|g| g.tiles.iter().map(|t| tile_look(*t, g.claimed).1))
        .map(|text| text_px(&text))
        .fold(0.0, f64::max);
    let mut group_x = Vec::with_capacity(h.groups.len());
    let mut x = 0.0;
    for g in &h.groups {
        group_x.push(x);
        x += g.columns.len() as f64 * tile_w + GAP_PX;
    }
    let grid_w = (x - GAP_PX).max(0.0);
    Layout {
        label_w,
        tile_w,
        tile_h,
        header_h,
        names_fit,
        group_x,
        grid_w,
        show_values: h.values_on_tiles && widest <= tile_w + 4.0 && tile_h >= 18.0,
    }
}

/// What the colour scale is labelled.
fn scale_name(h: &Heatmap) -> &'static str {
    if h.claimed.is_some() {
        "ratio"
    } else {
        "effect"
    }
}

/// Labels as points without a dot; `colours` colour the text (one for all, or one each).
fn text_points(at: Vec<[f32; 2]>, text: Vec<String>, colours: Vec<[u8; 3]>) -> rerun::Points2D {
    rerun::Points2D::new(at)
        .with_labels(text)
        .with_colors(colours.into_iter().map(rgb))
        .with_radii([Radius::new_scene_units(0.0)])
        .with_show_labels(true)
        .with_draw_order(30.0)
}

/// A heatmap under `base`: per group an image of its tiles (one pixel per tile, scaled), thin
/// outlines, thick dark ones where significant, the label of each tile, the group titles, the
/// row and column names, and the colour scale's swatches with their ratios.
fn log_heatmap(recorder: &Recorder, h: &Heatmap, base: &str) -> anyhow::Result<()> {
    let rec = recorder.stream();
    let l = layout(h);
    let n_rows = h.rows.len();
    let f = |x: f64| x as f32;
    let mut outline_mins = Vec::new();
    let mut significant_mins = Vec::new();
    let mut value_at = Vec::new();
    let mut values = Vec::new();
    let mut value_rgb = Vec::new();
    let mut column_at = Vec::new();
    let mut columns = Vec::new();
    let mut title_mins = Vec::new();
    let mut title_sizes = Vec::new();
    let mut titles = Vec::new();
    for (g, (group, &x0)) in h.groups.iter().zip(&l.group_x).enumerate() {
        let n_cols = group.columns.len();
        let mut pixels = Vec::with_capacity(n_rows * n_cols * 3);
        for r in 0..n_rows {
            for c in 0..n_cols {
                let tile = group.tiles.get(r * n_cols + c).copied().flatten();
                let (fill, text, text_rgb) = tile_look(tile, group.claimed);
                pixels.extend_from_slice(&fill);
                let (x, y) = (x0 + c as f64 * l.tile_w, r as f64 * l.tile_h);
                outline_mins.push([f(x), f(y)]);
                if tile.is_some_and(|t| t.verdict != Verdict::Inconclusive) {
                    significant_mins.push([f(x + 2.0), f(y + 2.0)]);
                }
                value_at.push([f(x + l.tile_w / 2.0), anchor_y(y, l.tile_h)]);
                values.push(text);
                value_rgb.push(text_rgb);
            }
        }
        if n_rows > 0 && n_cols > 0 {
            // One call, so that the two land in one chunk whatever the batcher's timing.
            let place = rerun::Transform3D::from_translation_scale(
                [f(x0), 0.0, 0.0],
                [f(l.tile_w), f(l.tile_h), 1.0],
            );
            let image = rerun::Image::from_rgb24(pixels, [n_cols as u32, n_rows as u32]);
            rec.log_static(
                format!("{base}/tiles/{g}"),
                &[&place as &dyn rerun::AsComponents, &image],
            )?;
        }
        for (c, name) in group.columns.iter().enumerate() {
            column_at.push([
                f(x0 + (c as f64 + 0.5) * l.tile_w),
                anchor_y(-LINE_PX, LINE_PX),
            ]);
            columns.push(name.clone());
        }
        if let Some(t) = group.title {
            let title_top = if l.names_fit {
                -l.header_h
            } else {
                -l.header_h + LINE_PX
            };
            title_mins.push([f(x0 + 2.0), f(title_top)]);
            title_sizes.push([f(n_cols as f64 * l.tile_w - 4.0), 1.0]);
            titles.push(t.to_string());
        }
    }
    let tile_size = [f(l.tile_w), f(l.tile_h)];
    rec.log_static(
        format!("{base}/outlines"),
        &rerun::Boxes2D::from_mins_and_sizes(
            outline_mins.clone(),
            vec![tile_size; outline_mins.len()],
        )
        .with_colors([rgb(THIN_OUTLINE_RGB)])
        .with_radii([Radius::new_ui_points(0.5)])
        .with_draw_order(20.0),
    )?;
    let inner = [f(l.tile_w - 4.0), f(l.tile_h - 4.0)];
    rec.log_static(
        format!("{base}/significant"),
        &rerun::Boxes2D::from_mins_and_sizes(
            significant_mins.clone(),
            vec![inner; significant_mins.len()],
        )
        .with_colors([rgb(SIGNIFICANT_OUTLINE_RGB)])
        .with_radii([Radius::new_ui_points(1.5)])
        .with_draw_order(21.0),
    )?;
    if l.show_values {
        rec.log_static(
            format!("{base}/values"),
            &text_points(value_at, values, value_rgb),
        )?;
    }
    if !titles.is_empty() {
        // A hairline over each group; its label, wrapped to the group's width, below it.
        rec.log_static(
            format!("{base}/titles"),
            &rerun::Boxes2D::from_mins_and_sizes(title_mins, title_sizes)
                .with_labels(titles)
                .with_colors([rgb(TEXT_RGB)])
                .with_radii([Radius::new_ui_points(0.5)])
                .with_show_labels(true)
                .with_draw_order(30.0),
        )?;
    }
    if !l.names_fit
        && let Some(first) = h.groups.first()
    {
        // Too narrow for a name per column: one line at the top gives the order in each group.
        column_at = vec![[f(l.grid_w / 2.0), anchor_y(-l.header_h, LINE_PX)]];
        columns = vec![format!(
            "in each, left to right: {}",
            first.columns.join(" · ")
        )];
    }
    rec.log_static(
        format!("{base}/columns"),
        &text_points(column_at, columns, vec![TEXT_RGB]),
    )?;

    // Row names left of the tiles, the axes' names above them, the scale's name beside it.
    let grid_h = n_rows as f64 * l.tile_h;
    let scale_top = grid_h + GAP_PX;
    let row_x = f(-l.label_w / 2.0 - 4.0);
    let mut row_at: Vec<[f32; 2]> = (0..n_rows)
        .map(|r| [row_x, anchor_y(r as f64 * l.tile_h, l.tile_h)])
        .collect();
    let mut row_text = h.rows.to_vec();
    row_at.push([row_x, anchor_y(-LINE_PX, LINE_PX)]);
    row_text.push(h.row_header.to_string());
    row_at.push([row_x, anchor_y(scale_top, SWATCH_H_PX)]);
    row_text.push(scale_name(h).to_string());
    rec.log_static(
        format!("{base}/rows"),
        &text_points(row_at, row_text, vec![TEXT_RGB]),
    )?;

    let (colours, words): (Vec<[u8; 3]>, Vec<String>) = match h.claimed {
        Some(claimed) => SCALE_RATIOS
            .iter()
            .map(|&r| (effect_rgb(r, claimed), format!("{r}")))
            .unzip(),
        None => SCALE_RATIOS
            .iter()
            .zip(SCALE_WORDS)
            .map(|(&r, w)| (effect_rgb(r, Claimed::Lower), w.to_string()))
            .unzip(),
    };
    // A fifth of the grid each, within what their labels need and 90 pixels.
    let widest_word = words.iter().map(|w| text_px(w) + 4.0).fold(0.0, f64::max);
    let swatch_w =
        (l.grid_w / colours.len().max(1) as f64).clamp(widest_word, widest_word.max(90.0));
    let swatch_at: Vec<[f32; 2]> = (0..colours.len())
        .map(|k| {
            // Under its swatch, on the view's background.
            [f((k as f64 + 0.5) * swatch_w), f(scale_top + SWATCH_H_PX)]
        })
        .collect();
    let place = rerun::Transform3D::from_translation_scale(
        [0.0, f(scale_top), 0.0],
        [f(swatch_w), f(SWATCH_H_PX), 1.0],
    );
    let image = rerun::Image::from_rgb24(colours.concat(), [colours.len() as u32, 1]);
    rec.log_static(
        format!("{base}/scale"),
        &[&place as &dyn rerun::AsComponents, &image],
    )?;
    rec.log_static(
        format!("{base}/scale_labels"),
        &text_points(swatch_at, words, vec![TEXT_RGB]),
    )?;
    // A faint frame around everything: it also makes the view's initial bounds take in the
    // labels, which reach beyond the points they hang on.
    let right = l.grid_w.max(swatch_w * colours.len() as f64) + 8.0;
    let (left, top) = (-l.label_w - 12.0, -l.header_h - 6.0);
    rec.log_static(
        format!("{base}/frame"),
        &rerun::Boxes2D::from_mins_and_sizes(
            [[f(left), f(top)]],
            [[
                f(right - left),
                f(scale_top + SWATCH_H_PX + LINE_PX + 4.0 - top),
            ]],
        )
        .with_colors([rgb(FRAME_RGB)])
        .with_radii([Radius::new_ui_points(0.5)]),
    )?;
    Ok(())
}

/// How to read the heatmaps, each claim's tally, and the cells' entity names.
fn legend(atlas: &AtlasRecord, cell_keys: &[String]) -> String {
    let mut out = String::from(
        "# Reading the heatmaps\n\n\
         One tile per cell of the sweep: rows are the values of the other axes, columns the \
         environments. The \"all claims\" tab shows every claim side by side (colours and outlines); \
         the tab of each claim adds the numbers.\n\n\
         - **Colour**: the ratio of the mean final feature-expectation errors (the \
         claimed-better strategy over its baseline; for `worst` and `>` claims, the \
         claimed-worse over the other), on a log scale: **blue** lies in the claim's \
         direction, **red** against it, near-white means no difference; the colour is full \
         at 4x or 1/4. The swatches under each heatmap give the scale (in ratios, or in the \
         overview as for / against the claim); grey: not tested in that cell.\n\
         - **Label** (where the tiles have room): the ratio and ✓ holds (claimed direction, Holm-corrected p < 0.05), \
         ✗ significant the other way, · not significant; – not tested.\n\
         - **Thick dark outline**: significant after Holm's correction (✓ or ✗).\n\n\
         The view titles count the cells of each verdict. The numbers behind each tile are \
         under `claims/<claim>/<cell>/{ratio, p_holm, holds}` (for `ilirl check`), the mean \
         curves under `cells/<cell>/feature_error/<strategy>`: a view per cell, or with many \
         cells one per environment, where the legend has an entry per strategy and hovering \
         a line names its cell.\n\n\
         | claim | ✓ holds | ✗ opposite | · not significant | not tested |\n|---|---|---|---|---|\n",
    );
    for c in &atlas.claims {
        let (h, o, i) = counts(c);
        let untested = atlas.cells.len().saturating_sub(h + o + i);
        let _ = writeln!(out, "| {} | {h} | {o} | {i} | {untested} |", c.name);
    }
    out.push_str("\n## Cells\n\n| entity | cell |\n|---|---|\n");
    for (c, key) in atlas.cells.iter().zip(cell_keys) {
        let _ = writeln!(out, "| `cells/{key}` | {} |", c.name);
    }
    out
}

/// The layout: a tab with every heatmap, a tab per claim, the curves, the tables.
/// Most tile columns (claims x environments) and rows with which the overview opens first.
const OVERVIEW_FIRST_MAX_COLUMNS: usize = 32;
const OVERVIEW_FIRST_MAX_ROWS: usize = 12;

fn blueprint(atlas: &AtlasRecord, cell_keys: &[String], claim_keys: &[String]) -> Blueprint {
    let heatmap = |claim: &ClaimRecord, key: &str| -> ContainerLike {
        Spatial2DView::new(view_title(claim))
            .with_origin(format!("/atlas/{key}"))
            .into()
    };
    let legend = || -> ContainerLike {
        TextDocumentView::new("legend")
            .with_origin("/legend")
            .into()
    };
    let mut tabs: Vec<ContainerLike> = Vec::new();
    let overview = (atlas.claims.len() > 1).then(|| -> ContainerLike {
        Horizontal::new([
            Spatial2DView::new("every claim (marks only; a tab per claim has the ratios)")
                .with_origin("/overview")
                .into(),
            legend(),
        ])
        .with_column_shares([3.0, 1.0])
        .with_name("all claims")
        .into()
    });
    // The overview opens first while it stays legible; a large sweep's (the shipped one: 13
    // claims x 4 environments x 32 rows) opens on the first claim's heatmap instead, with the
    // overview after the claims.
    let dense = atlas.claims.len() * atlas.columns.len() > OVERVIEW_FIRST_MAX_COLUMNS
        || atlas.rows.len() > OVERVIEW_FIRST_MAX_ROWS;
    let mut overview = overview;
    if !dense && let Some(o) = overview.take() {
        tabs.push(o);
    }
    for (c, k) in atlas.claims.iter().zip(claim_keys) {
        tabs.push(
            Horizontal::new([heatmap(c, k), legend()])
                .with_column_shares([3.0, 1.0])
                .with_name(c.name.clone())
                .into(),
        );
    }
    if let Some(o) = overview {
        tabs.push(o);
    }
    let mut curves: Vec<ContainerLike> = Vec::new();
    if atlas.cells.len() <= MAX_CELL_VIEWS {
        for (cell, key) in atlas.cells.iter().zip(cell_keys) {
            let column = atlas.columns.get(cell.column).map_or("", String::as_str);
            let row = atlas.rows.get(cell.row).map_or("", String::as_str);
            curves.push(
                TimeSeriesView::new(format!("{column} · {row}"))
                    .with_origin(format!("/cells/{key}/feature_error"))
                    .into(),
            );
        }
    } else {
        for (c, column) in atlas.columns.iter().enumerate() {
            let contents: Vec<String> = atlas
                .cells
                .iter()
                .zip(cell_keys)
                .filter(|(cell, _)| cell.column == c)
                .map(|(_, key)| format!("/cells/{key}/feature_error/**"))
                .collect();
            let n = contents.len();
            curves.push(
                TimeSeriesView::new(format!("{column}: every cell ({n})"))
                    .with_origin("/cells")
                    .with_contents(contents)
                    .into(),
            );
        }
    }
    tabs.push(
        Grid::new(curves)
            .with_name("mean feature-expectation error")
            .into(),
    );
    tabs.push(
        TextDocumentView::new("tables")
            .with_origin("/tables")
            .into(),
    );
    // Nothing here plays over time: the curves' steps are their x axis.
    Blueprint::new(Tabs::new(tabs))
        .with_time_panel(TimePanel::new().with_state(PanelState::Collapsed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entity_parts_are_safe_and_readable() {
        assert_eq!(entity_part("r-cirl < random"), "r-cirl_lt_random");
        assert_eq!(
            entity_part("spirl-0.01 < batch (same steps)"),
            "spirl-0.01_lt_batch_same_steps"
        );
        assert_eq!(entity_part("anti-p > random"), "anti-p_gt_random");
        assert_eq!(entity_part("__x"), "x");
        assert_eq!(entity_part("/ /"), "x");
        assert_eq!(entity_part(".5"), "v.5");
        assert_eq!(entity_part("état"), "tat");
        assert_eq!(
            unique(vec!["a".into(), "a".into(), "a".into()]),
            ["a", "a-2", "a-3"]
        );
    }

    #[test]
    fn the_claimed_direction_is_blue_whichever_way_it_points() {
        let blue = |c: [u8; 3]| c[2] > c[0];
        assert!(blue(effect_rgb(0.5, Claimed::Lower)));
        assert!(!blue(effect_rgb(2.0, Claimed::Lower)));
        assert!(blue(effect_rgb(2.0, Claimed::Higher)));
        assert!(!blue(effect_rgb(0.5, Claimed::Higher)));
        assert_eq!(effect_rgb(f64::NAN, Claimed::Lower), UNDEFINED_RGB);
        assert_eq!(effect_rgb(0.0, Claimed::Lower), UNDEFINED_RGB);
        assert_eq!(ratio_text(0.614), "0.61");
        assert_eq!(ratio_text(140.2), "140");
    }

    #[test]
    fn long_row_labels_get_a_wider_column_and_crowded_tiles_lose_their_text() {
        let rows: Vec<String> = vec!["minibatch · sgd".into(), "global · adam".into()];
        let columns: Vec<String> = vec!["grid1".into(), "hanoi".into()];
        let tile = ClaimTile {
            cell: 0,
            ratio: 0.61,
            p_holm: 0.01,
            verdict: Verdict::Holds,
        };
        let heatmap = |rows: &[String], row_header: &'static str, n_groups: usize| {
            let l = layout(&Heatmap {
                rows,
                row_header,
                groups: (0..n_groups)
                    .map(|_| Group {
                        title: Some("spirl-0.01 < batch (same steps)"),
                        claimed: Claimed::Lower,
                        columns: &columns,
                        tiles: vec![Some(&tile); rows.len() * columns.len()],
                    })
                    .collect(),
                values_on_tiles: true,
                claimed: None,
            });
            (l.label_w, l.show_values, l.header_h)
        };
        let (short, readable, header) = heatmap(&rows, "a · b", 1);
        let (long, _, _) = heatmap(&rows, "learner_start · normalise · optimizer", 1);
        assert!(long > short);
        assert!(
            readable && header > LINE_PX,
            "a wrapped title makes the header taller"
        );
        let many: Vec<String> = (0..80).map(|i| format!("row {i}")).collect();
        let (_, crowded, _) = heatmap(&many, "a", 7);
        assert!(!crowded);
    }
}
