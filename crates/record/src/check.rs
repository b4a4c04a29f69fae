//! `ilirl check` expectations: `reducer(path) op reducer(path)` or `reducer(path) op number`,
//! reducers `last`, `first`, `min`, `max`, `mean` over a logged scalar series, comparisons
//! `<`, `<=`, `>`, `>=`, `==`, `!=`. Parsing and evaluation are pure; reading is `read`'s.

/// A reducer over a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reducer {
    Last,
    First,
    Min,
    Max,
    Mean,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    Reduce { reducer: Reducer, path: String },
    Number(f64),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

/// A parsed expectation.
#[derive(Debug, Clone, PartialEq)]
pub struct Expectation {
    pub text: String,
    pub left: Term,
    pub op: Comparison,
    pub right: Term,
}

/// Why an expectation could not be parsed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParseError {
    #[error("expectation {text:?}: no comparison (use <, <=, >, >=, == or !=)")]
    NoComparison { text: String },
    #[error(
        "expectation {text:?}: {side} side {term:?} is neither a number nor reducer(path) with reducer last, first, min, max or mean"
    )]
    BadTerm {
        text: String,
        side: &'static str,
        term: String,
    },
}

impl Reducer {
    fn parse(s: &str) -> Option<Reducer> {
        Some(match s {
            "last" => Reducer::Last,
            "first" => Reducer::First,
            "min" => Reducer::Min,
            "max" => Reducer::Max,
            "mean" => Reducer::Mean,
            _ => return None,
        })
    }

    /// The reduced value of a non-empty series.
    pub fn apply(self, values: &[f64]) -> Option<f64> {
        if values.is_empty() {
            return None;
        }
        Some(match self {
            Reducer::Last => values[values.len() - 1],
            Reducer::First => values[0],
            Reducer::Min => values.iter().copied().fold(f64::INFINITY, f64::min),
            Reducer::Max => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Reducer::Mean => values.iter().sum::<f64>() / values.len() as f64,
        })
    }
}

impl Comparison {
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Comparison::Lt => a < b,
            Comparison::Le => a <= b,
            Comparison::Gt => a > b,
            Comparison::Ge => a >= b,
            Comparison::Eq => a == b,
            Comparison::Ne => a != b,
        }
    }
}

fn parse_term(text: &str, side: &'static str, raw: &str) -> Result<Term, ParseError> {
    let t = raw.trim();
    if let Ok(x) = t.parse::<f64>()
        && x.is_finite()
    {
        return Ok(Term::Number(x));
    }
    let bad = || ParseError::BadTerm {
        text: text.to_string(),
        side,
        term: t.to_string(),
    };
    let open = t.find('(').ok_or_else(bad)?;
    if !t.ends_with(')') {
        return Err(bad());
    }
    let reducer = Reducer::parse(t[..open].trim()).ok_or_else(bad)?;
    let path = t[open + 1..t.len() - 1]
        .trim()
        .trim_start_matches('/')
        .to_string();
    if path.is_empty() || path.contains(['(', ')']) {
        return Err(bad());
    }
    Ok(Term::Reduce { reducer, path })
}

/// Parse one expectation.
pub fn parse(text: &str) -> Result<Expectation, ParseError> {
    // Two-character operators first, so `<=` is not read as `<`.
    let ops = [
        ("<=", Comparison::Le),
        (">=", Comparison::Ge),
        ("==", Comparison::Eq),
        ("!=", Comparison::Ne),
        ("<", Comparison::Lt),
        (">", Comparison::Gt),
    ];
    for (sym, op) in ops {
        if let Some(i) = text.find(sym) {
            let left = parse_term(text, "left", &text[..i])?;
            let right = parse_term(text, "right", &text[i + sym.len()..])?;
            return Ok(Expectation {
                text: text.trim().to_string(),
                left,
                op,
                right,
            });
        }
    }
    Err(ParseError::NoComparison {
        text: text.to_string(),
    })
}

impl Expectation {
    /// Entity paths the expectation reads.
    pub fn paths(&self) -> Vec<&str> {
        [&self.left, &self.right]
            .into_iter()
            .filter_map(|t| match t {
                Term::Reduce { path, .. } => Some(path.as_str()),
                Term::Number(_) => None,
            })
            .collect()
    }
}

/// Levenshtein distance, for suggesting the entity paths closest to a missing one.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The `n` paths closest to `missing`.
pub fn closest<'a>(missing: &str, paths: &'a [String], n: usize) -> Vec<&'a str> {
    let mut scored: Vec<(usize, &str)> = paths
        .iter()
        .map(|p| (edit_distance(missing, p), p.as_str()))
        .collect();
    scored.sort();
    scored.into_iter().take(n).map(|(_, p)| p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_documented_forms() {
        let e = parse("last(metrics/r-cirl/feature_error) < last(/metrics/random/feature_error)")
            .unwrap();
        assert_eq!(e.op, Comparison::Lt);
        assert_eq!(
            e.paths(),
            vec![
                "metrics/r-cirl/feature_error",
                "metrics/random/feature_error"
            ]
        );
        let e = parse("max(metrics/spirl-0.01/feature_error) <= 0.1").unwrap();
        assert_eq!(e.op, Comparison::Le);
        assert_eq!(e.right, Term::Number(0.1));
        assert!(matches!(
            parse("last(x) ~ 3"),
            Err(ParseError::NoComparison { .. })
        ));
        assert!(matches!(
            parse("median(x) < 3"),
            Err(ParseError::BadTerm { .. })
        ));
        assert!(matches!(
            parse("last(x < 3"),
            Err(ParseError::BadTerm { .. })
        ));
    }

    #[test]
    fn reducers_and_suggestions() {
        let v = [3.0, 1.0, 2.0];
        assert_eq!(Reducer::Last.apply(&v), Some(2.0));
        assert_eq!(Reducer::Min.apply(&v), Some(1.0));
        assert_eq!(Reducer::Mean.apply(&v), Some(2.0));
        assert_eq!(Reducer::Max.apply(&[]), None);
        let paths = vec![
            "metrics/random/feature_error".to_string(),
            "metrics/r-cirl/feature_error".to_string(),
        ];
        assert_eq!(
            closest("metrics/rcirl/feature_error", &paths, 1),
            vec!["metrics/r-cirl/feature_error"]
        );
    }
}
