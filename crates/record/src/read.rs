//! Reading logged scalars back from a `.rrd` file through rerun's dataframe API.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, bail};
use rerun::dataframe::{ChunkStoreConfig, EntityPath, QueryEngine, QueryExpression, TimelineName};
use rerun::external::arrow::array::{Array, AsArray};
use rerun::external::arrow::datatypes::{Float64Type, Int64Type};

/// The timeline every ilirl curve is logged on.
pub const STEP: &str = "step";

/// The recording of a `.rrd` file, ready for queries.
pub struct RrdScalars {
    engine: QueryEngine<rerun::dataframe::StorageEngine>,
    paths: Vec<String>,
}

fn scalar_column(component: &str) -> bool {
    component == "Scalars:scalars"
}

impl RrdScalars {
    /// Open `path` and find its recording (not the blueprint).
    pub fn open(path: &Path) -> anyhow::Result<RrdScalars> {
        if !path.exists() {
            bail!("{}: no such file", path.display());
        }
        let engines = QueryEngine::from_rrd_filepath(&ChunkStoreConfig::DEFAULT, path)
            .with_context(|| format!("{}: not a readable .rrd file", path.display()))?;
        let Some((_, engine)) = engines.into_iter().find(|(id, _)| id.is_recording()) else {
            bail!("{}: holds no recording", path.display());
        };
        let mut paths: Vec<String> = engine
            .schema()
            .components
            .iter()
            .filter(|c| scalar_column(c.component.as_str()))
            .map(|c| {
                c.entity_path
                    .to_string()
                    .trim_start_matches('/')
                    .to_string()
            })
            .collect();
        paths.sort();
        paths.dedup();
        Ok(RrdScalars { engine, paths })
    }

    /// Entity paths that hold scalars, without the leading `/`, sorted.
    pub fn paths(&self) -> &[String] {
        &self.paths
    }

    /// `(step, value)` pairs of one scalar entity, in step order.
    pub fn series(&self, path: &str) -> anyhow::Result<Vec<(i64, f64)>> {
        let entity = EntityPath::parse_forgiving(path);
        let query = QueryExpression {
            filtered_index: Some(TimelineName::from_static_str(STEP)),
            view_contents: Some([(entity.clone(), None)].into_iter().collect()),
            ..Default::default()
        };
        let column = format!("{entity}:Scalars:scalars");
        let mut out = Vec::new();
        for batch in self.engine.query(query).into_batch_iter() {
            let (Some(steps), Some(values)) =
                (batch.column_by_name(STEP), batch.column_by_name(&column))
            else {
                continue;
            };
            let steps = steps
                .as_primitive_opt::<Int64Type>()
                .context("step column is not Int64")?;
            let lists = values
                .as_list_opt::<i32>()
                .context("scalar column is not a list")?;
            for row in 0..batch.num_rows() {
                if lists.is_null(row) || steps.is_null(row) {
                    continue;
                }
                let v = lists.value(row);
                let v = v
                    .as_primitive_opt::<Float64Type>()
                    .context("scalars are not f64")?;
                if !v.is_empty() {
                    out.push((steps.value(row), v.value(0)));
                }
            }
        }
        out.sort_by_key(|&(t, _)| t);
        Ok(out)
    }

    /// Every scalar series at once (for tests and small files).
    pub fn all_series(&self) -> anyhow::Result<BTreeMap<String, Vec<(i64, f64)>>> {
        self.paths
            .iter()
            .map(|p| Ok((p.clone(), self.series(p)?)))
            .collect()
    }
}
