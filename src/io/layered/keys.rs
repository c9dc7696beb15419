//! TOML tables by dotted key path: the value at a path, setting one, every leaf path, the line
//! of each key in a document, the nearest valid key to a mistyped one, and the names of the
//! value types as errors say them.

use std::collections::BTreeMap;

/// The type name of a TOML value, as errors say it.
pub(super) fn kind(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// Whether `given` may stand where `default` is (an integer where a float is, or the same
/// kind; arrays element by element against the default's first element).
pub(super) fn compatible(default: &toml::Value, given: &toml::Value) -> bool {
    use toml::Value::{Array, Float, Integer};
    match (default, given) {
        (Float(_), Integer(_)) => true,
        (Array(d), Array(g)) => match d.first() {
            Some(first) if !first.is_table() => g.iter().all(|v| compatible(first, v)),
            _ => true,
        },
        (d, g) => std::mem::discriminant(d) == std::mem::discriminant(g),
    }
}

/// Every leaf key path of a table, dotted.
pub(super) fn leaf_paths(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    let mut leaves = Vec::new();
    leaf_values(table, prefix, &mut leaves);
    out.extend(leaves.into_iter().map(|(path, _)| path));
}

/// Every leaf of `table` with its dotted path, as [`leaf_paths`]: a quoted key with a dot in
/// it (`"scene.start_jitter_m" = 0.03`, as sweep specs write keys) reads as that path.
pub(super) fn leaf_values(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => leaf_values(t, &path, out),
            _ => out.push((path, v.clone())),
        }
    }
}

/// Levenshtein distance of two strings, in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The valid key nearest to `key`: the closest full path, or the closest last segment.
pub(super) fn nearest(defaults: &toml::Table, key: &str) -> Option<String> {
    let mut all = Vec::new();
    leaf_paths(defaults, "", &mut all);
    let last = key.rsplit('.').next().unwrap_or(key);
    all.into_iter().min_by_key(|p| {
        let tail = p.rsplit('.').next().unwrap_or(p);
        edit_distance(p, key).min(edit_distance(tail, last) + 1)
    })
}

/// The value at a dotted path of a table.
pub(super) fn get<'a>(table: &'a toml::Table, path: &[&str]) -> Option<&'a toml::Value> {
    let (first, rest) = path.split_first()?;
    let v = table.get(*first)?;
    if rest.is_empty() {
        Some(v)
    } else {
        get(v.as_table()?, rest)
    }
}

/// Sets the value at a dotted path, making tables on the way.
pub(super) fn put(table: &mut toml::Table, path: &[&str], value: toml::Value) {
    let Some((first, rest)) = path.split_first() else {
        return;
    };
    if rest.is_empty() {
        table.insert((*first).to_owned(), value);
        return;
    }
    let entry = table
        .entry((*first).to_owned())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if !entry.is_table() {
        *entry = toml::Value::Table(toml::Table::new());
    }
    if let toml::Value::Table(t) = entry {
        put(t, rest, value);
    }
}

/// The line (1-based) of every key path in a TOML document.
pub fn key_lines(text: &str, doc: &toml_edit::Document<&str>) -> BTreeMap<String, usize> {
    fn line_of(text: &str, offset: usize) -> usize {
        text[..offset.min(text.len())].matches('\n').count() + 1
    }
    fn walk(
        text: &str,
        table: &dyn toml_edit::TableLike,
        prefix: &str,
        out: &mut BTreeMap<String, usize>,
    ) {
        for (k, item) in table.iter() {
            let path = if prefix.is_empty() {
                k.to_owned()
            } else {
                format!("{prefix}.{k}")
            };
            if let Some(span) = table.key(k).and_then(|key| key.span()) {
                out.entry(path.clone()).or_insert(line_of(text, span.start));
            }
            if let Some(t) = item.as_table_like() {
                walk(text, t, &path, out);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(text, doc.as_table(), "", &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("stiffness", "stifness"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
