//! A minimal MJCF writer: elements with ordered attributes, rendered with two-space indents.
//! Numbers use Rust's shortest round-trip formatting, so output is deterministic.

use std::fmt::Write as _;

/// An XML element under construction.
#[derive(Debug, Clone, Default)]
pub struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
}

#[derive(Debug, Clone)]
enum Node {
    Element(Element),
    Comment(String),
}

impl Element {
    /// An element with tag `name`, no attributes and no children.
    pub fn new(name: &str) -> Element {
        Element {
            name: name.to_owned(),
            ..Element::default()
        }
    }

    /// Adds an attribute with a text value.
    pub fn attr(mut self, key: &str, value: impl Into<String>) -> Element {
        self.attrs.push((key.to_owned(), value.into()));
        self
    }

    /// Adds an attribute holding one number.
    pub fn num(self, key: &str, value: f64) -> Element {
        self.attr(key, fmt_num(value))
    }

    /// Adds an attribute holding a space-separated list of numbers.
    pub fn nums(self, key: &str, values: &[f64]) -> Element {
        self.attr(key, fmt_nums(values))
    }

    /// Appends a child element.
    pub fn child(mut self, child: Element) -> Element {
        self.children.push(Node::Element(child));
        self
    }

    /// Appends child elements, in order.
    pub fn children(mut self, children: impl IntoIterator<Item = Element>) -> Element {
        self.children
            .extend(children.into_iter().map(Node::Element));
        self
    }

    /// Appends an XML comment (a `--` in it is broken up, as XML forbids it there).
    pub fn comment(mut self, text: &str) -> Element {
        self.children.push(Node::Comment(text.to_owned()));
        self
    }

    /// Renders the element and its children.
    pub fn render(&self) -> String {
        let mut out = String::new();
        self.render_into(&mut out, 0);
        out
    }

    fn render_into(&self, out: &mut String, depth: usize) {
        let indent = "  ".repeat(depth);
        let _ = write!(out, "{indent}<{}", self.name);
        for (k, v) in &self.attrs {
            let _ = write!(out, " {k}=\"{}\"", escape(v));
        }
        if self.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for child in &self.children {
            match child {
                Node::Element(e) => e.render_into(out, depth + 1),
                Node::Comment(c) => {
                    let _ = writeln!(out, "{indent}  <!-- {} -->", c.replace("--", "- -"));
                }
            }
        }
        let _ = writeln!(out, "{indent}</{}>", self.name);
    }
}

/// Formats a number in Rust's shortest round-trip form. Values within 1e-12 of zero are
/// written as "0": they are trigonometric noise (cos(π/2) = 6.1e-17), not data.
pub fn fmt_num(v: f64) -> String {
    if v.abs() < 1e-12 {
        return "0".to_owned();
    }
    format!("{v}")
}

/// Formats numbers as [`fmt_num`] does, separated by single spaces (MJCF's list syntax).
pub fn fmt_nums(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| fmt_num(*v))
        .collect::<Vec<_>>()
        .join(" ")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_nested_elements_with_ordered_attributes() {
        let xml = Element::new("body")
            .attr("name", "a&b")
            .nums("pos", &[0.0, -0.0, 1.5])
            .child(Element::new("geom").num("size", 0.1))
            .render();
        assert_eq!(
            xml,
            "<body name=\"a&amp;b\" pos=\"0 0 1.5\">\n  <geom size=\"0.1\"/>\n</body>\n"
        );
    }

    #[test]
    fn trigonometric_noise_is_rounded_away() {
        assert_eq!(fmt_num(std::f64::consts::FRAC_PI_2.cos()), "0");
        assert_eq!(
            fmt_num(std::f64::consts::FRAC_1_SQRT_2),
            "0.7071067811865476"
        );
        assert_eq!(fmt_num(-0.0), "0");
    }
}
