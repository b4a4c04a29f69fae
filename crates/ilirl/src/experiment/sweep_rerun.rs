//! A sweep's results to its atlas recording: the cells' claims, curves and the Markdown atlas
//! handed to `ilirl_record::atlas` as plain data (rows and columns as `render_atlas` lays them
//! out). Must not import `cli` or `robot_experiment`; all rerun code is `ilirl_record`'s.

use std::path::Path;

use super::spec::SweepSpec;
use super::sweep::CellResult;
use ilirl_record::atlas::{
    self, AtlasCell, AtlasRecord, ClaimRecord, ClaimTile, Claimed, CurveRecord,
};

/// The labels of a cell's axes other than the environment.
fn row_labels(c: &CellResult) -> Vec<&(String, String)> {
    c.cell.labels.iter().filter(|(a, _)| a != "env").collect()
}

/// A name for the recording id: FNV-1a over the spec's strategies and axes, so that two specs
/// with the same seed get different recordings.
fn spec_hash(spec: &SweepSpec) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |s: &str| {
        for b in s.bytes().chain([0u8]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for s in &spec.strategies {
        eat(s);
    }
    for (axis, values) in &spec.axes {
        eat(axis);
        for v in values {
            eat(v);
        }
    }
    h
}

/// The atlas as the recording shows it; `tables` is the Markdown atlas (`render_atlas`).
pub fn atlas_record<'a>(
    spec_path: &Path,
    spec: &SweepSpec,
    cells: &'a [CellResult],
    tables: String,
) -> AtlasRecord<'a> {
    let mut columns: Vec<String> = Vec::new();
    let mut rows: Vec<Vec<&(String, String)>> = Vec::new();
    for c in cells {
        let column = c.cell.env_label().to_string();
        if !columns.contains(&column) {
            columns.push(column);
        }
        let row = row_labels(c);
        if !rows.contains(&row) {
            rows.push(row);
        }
    }
    let row_header = rows
        .first()
        .map(|r| {
            r.iter()
                .map(|(a, _)| a.as_str())
                .collect::<Vec<_>>()
                .join(" · ")
        })
        .unwrap_or_default();
    let row_names: Vec<String> = rows
        .iter()
        .map(|r| {
            if r.is_empty() {
                "all".to_string()
            } else {
                r.iter()
                    .map(|(_, v)| v.as_str())
                    .collect::<Vec<_>>()
                    .join(" · ")
            }
        })
        .collect();
    let atlas_cells: Vec<AtlasCell<'a>> = cells
        .iter()
        .map(|c| {
            let row = row_labels(c);
            let column = c.cell.env_label().to_string();
            AtlasCell {
                name: c.cell.name(),
                values: c.cell.labels.iter().map(|(_, v)| v.clone()).collect(),
                row: rows.iter().position(|r| *r == row).unwrap_or(0),
                column: columns.iter().position(|e| *e == column).unwrap_or(0),
                curves: c
                    .summary
                    .strategies
                    .iter()
                    .map(|s| CurveRecord {
                        strategy: s.strategy.clone(),
                        feature_error_mean: &s.feature_error_curve_mean,
                    })
                    .collect(),
            }
        })
        .collect();
    let mut claims: Vec<ClaimRecord> = Vec::new();
    for (i, c) in cells.iter().enumerate() {
        for x in &c.claims {
            let tile = ClaimTile {
                cell: i,
                ratio: x.ratio,
                p_holm: x.p_holm,
                verdict: x.verdict(),
            };
            match claims.iter_mut().find(|r| r.name == x.name) {
                Some(r) => r.tiles.push(tile),
                None => claims.push(ClaimRecord {
                    name: x.name.clone(),
                    // A claim's direction is part of its definition (`claims::cell_claims`):
                    // the same in every cell.
                    claimed: if x.direction < 0.0 {
                        Claimed::Lower
                    } else {
                        Claimed::Higher
                    },
                    tiles: vec![tile],
                }),
            }
        }
    }
    let config = serde_json::json!({
        "spec": spec_path.display().to_string(),
        "seeds": spec.seeds,
        "seed": spec.seed,
        "strategies": spec.strategies,
        "axes": spec
            .axes
            .iter()
            .map(|(a, v)| serde_json::json!({ "axis": a, "values": v }))
            .collect::<Vec<_>>(),
    });
    let name = spec_path.file_name().map_or_else(
        || spec_path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    AtlasRecord {
        recording_id: format!(
            "ilirl-sweep-seed{}-{}-{:016x}",
            spec.seed,
            spec.seeds,
            spec_hash(spec)
        ),
        title: format!("ilirl sweep: {name}"),
        seed: spec.seed,
        config_json: config.to_string(),
        axes: spec.axes.clone(),
        row_header,
        rows: row_names,
        columns,
        cells: atlas_cells,
        claims,
        tables_markdown: tables,
    }
}

/// Write the sweep's atlas recording to `path`, with `tables` (the Markdown atlas).
pub fn record_sweep(
    path: &Path,
    spec_path: &Path,
    spec: &SweepSpec,
    cells: &[CellResult],
    tables: String,
) -> anyhow::Result<()> {
    atlas::write(path, &atlas_record(spec_path, spec, cells, tables))
}
