//! JSON for people and programs: objects indented, short arrays of numbers on one line.

use serde_json::Value;
use std::fmt::Write as _;

/// Renders `value` as indented JSON whose arrays of scalars stay on one line, followed by a
/// newline. Any JSON parser reads it like `serde_json::to_string_pretty`.
pub fn to_pretty(value: &impl serde::Serialize) -> String {
    let value = serde_json::to_value(value).expect("plain data serialises");
    let mut out = String::new();
    render(&value, 0, &mut out);
    out.push('\n');
    out
}

fn render(v: &Value, depth: usize, out: &mut String) {
    let pad = "  ".repeat(depth + 1);
    match v {
        Value::Object(map) if !map.is_empty() => {
            out.push_str("{\n");
            for (i, (k, child)) in map.iter().enumerate() {
                let _ = write!(out, "{pad}{}: ", Value::String(k.clone()));
                render(child, depth + 1, out);
                out.push_str(if i + 1 < map.len() { ",\n" } else { "\n" });
            }
            let _ = write!(out, "{}}}", "  ".repeat(depth));
        }
        Value::Array(items) if items.iter().any(|x| x.is_object() || x.is_array()) => {
            out.push_str("[\n");
            for (i, child) in items.iter().enumerate() {
                out.push_str(&pad);
                render(child, depth + 1, out);
                out.push_str(if i + 1 < items.len() { ",\n" } else { "\n" });
            }
            let _ = write!(out, "{}]", "  ".repeat(depth));
        }
        Value::Array(items) => {
            let inner: Vec<String> = items.iter().map(Value::to_string).collect();
            let _ = write!(out, "[{}]", inner.join(", "));
        }
        scalar => out.push_str(&scalar.to_string()),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn arrays_of_numbers_stay_on_one_line_and_parse_back() {
        let v = serde_json::json!({"a": {"pos": [1.0, 2.5, -3.0]}, "b": [{"x": 1}], "s": "a,b"});
        let text = super::to_pretty(&v);
        assert!(text.contains("\"pos\": [1.0, 2.5, -3.0]"), "{text}");
        let back: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(back, v);
    }
}
