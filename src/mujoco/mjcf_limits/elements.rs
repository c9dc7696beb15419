//! The elements of an MJCF document as the scan sees them ([`Elem`]): from the parsed tree of
//! a well-formed document, or from a lenient scan of the start tags of one that is not, so
//! that MuJoCo can still give its own message for it.

use super::MAX_XML_NODES;

/// One element as the scan sees it.
pub(super) struct Elem {
    /// Its tag name, e.g. `body`.
    pub(super) tag: String,
    /// Attributes, entity references decoded.
    pub(super) attrs: Vec<(String, String)>,
    /// Byte offset of its start tag (the line is counted from it only for a message).
    pub(super) pos: usize,
    /// Inside a `<default>` (a default setting, not an object).
    pub(super) in_default: bool,
    /// Inside a `<composite>` (a template of what the composite makes).
    pub(super) in_composite: bool,
}

impl Elem {
    /// The value of attribute `name`, if it has one.
    pub(super) fn attribute(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// The elements of a well-formed document, with their context.
pub(super) fn elements_strict(text: &str) -> Result<Vec<Elem>, roxmltree::Error> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_XML_NODES,
    };
    let doc = roxmltree::Document::parse_with_options(text, options)?;
    let under =
        |node: roxmltree::Node, tag: &str| node.ancestors().skip(1).any(|a| a.has_tag_name(tag));
    Ok(doc
        .descendants()
        .filter(roxmltree::Node::is_element)
        .map(|n| Elem {
            tag: n.tag_name().name().to_owned(),
            attrs: n
                .attributes()
                .map(|a| (a.name().to_owned(), a.value().to_owned()))
                .collect(),
            pos: n.range().start,
            in_default: under(n, "default"),
            in_composite: under(n, "composite"),
        })
        .collect())
}

/// The start tags of a document that is not well-formed XML, for which MuJoCo (tinyxml2,
/// more lenient) must still give its own message: every `<name attr="value" ...>` outside
/// comments, CDATA and declarations, with tinyxml2's entity decoding. Without a tree every
/// element counts as an object, which over-counts only files MuJoCo will mostly refuse.
pub(super) fn elements_lenient(text: &str) -> Vec<Elem> {
    // Byte offsets throughout: a mutated file can put any byte anywhere.
    let b = text.as_bytes();
    let find = |from: usize, pat: &[u8]| {
        b.get(from..)
            .and_then(|rest| rest.windows(pat.len()).position(|w| w == pat))
            .map(|p| from + p)
    };
    let skip_to = |from: usize, end: &[u8]| find(from, end).map_or(b.len(), |p| p + end.len());
    let lossy = |r: std::ops::Range<usize>| String::from_utf8_lossy(&b[r]).into_owned();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(start) = find(i, b"<") {
        let rest = &b[start..];
        if rest.starts_with(b"<!--") {
            i = skip_to(start, b"-->");
            continue;
        }
        if rest.starts_with(b"<![CDATA[") {
            i = skip_to(start, b"]]>");
            continue;
        }
        if rest.starts_with(b"<?") || rest.starts_with(b"<!") || rest.starts_with(b"</") {
            i = skip_to(start, b">");
            continue;
        }
        let mut j = start + 1;
        while j < b.len() && !b[j].is_ascii_whitespace() && !b"/><".contains(&b[j]) {
            j += 1;
        }
        let tag = lossy(start + 1..j);
        let mut attrs = Vec::new();
        while j < b.len() {
            if b[j].is_ascii_whitespace() || b[j] == b'/' {
                j += 1;
                continue;
            }
            if b[j] == b'>' || b[j] == b'<' {
                break;
            }
            let key_start = j;
            while j < b.len() && !b"= \t\r\n/><".contains(&b[j]) {
                j += 1;
            }
            let key = lossy(key_start..j);
            while j < b.len() && b[j].is_ascii_whitespace() {
                j += 1;
            }
            if j < b.len() && b[j] == b'=' {
                j += 1;
                while j < b.len() && b[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j < b.len() && (b[j] == b'"' || b[j] == b'\'') {
                    let value_start = j + 1;
                    let value_end = find(value_start, &[b[j]]).unwrap_or(b.len());
                    attrs.push((key, decode_entities(&lossy(value_start..value_end))));
                    j = (value_end + 1).min(b.len());
                }
            } else if j == key_start {
                j += 1;
            }
        }
        out.push(Elem {
            tag,
            attrs,
            pos: start,
            in_default: false,
            in_composite: false,
        });
        i = j.max(start + 1);
    }
    out
}

/// Decodes XML's five named entities and numeric character references, as tinyxml2 does in
/// attribute values; anything else is kept as written.
fn decode_entities(value: &str) -> String {
    let mut out = String::with_capacity(value.len());
    let mut rest = value;
    while let Some(p) = rest.find('&') {
        out.push_str(&rest[..p]);
        rest = &rest[p..];
        let Some(end) = rest.find(';').filter(|&e| e <= 12) else {
            out.push('&');
            rest = &rest[1..];
            continue;
        };
        let name = &rest[1..end];
        let decoded = match name {
            "lt" => Some('<'),
            "gt" => Some('>'),
            "amp" => Some('&'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => name
                .strip_prefix("#x")
                .or_else(|| name.strip_prefix("#X"))
                .and_then(|h| u32::from_str_radix(h, 16).ok())
                .or_else(|| name.strip_prefix('#').and_then(|d| d.parse().ok()))
                .and_then(char::from_u32),
        };
        match decoded {
            Some(c) => {
                out.push(c);
                rest = &rest[end + 1..];
            }
            None => {
                out.push('&');
                rest = &rest[1..];
            }
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entities_are_decoded_as_tinyxml2_does() {
        assert_eq!(decode_entities("a&lt;&#x41;&#66;&bogus;&"), "a<AB&bogus;&");
    }
}
