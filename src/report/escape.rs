//! Escaping of text that came from input files (UFF id lines, CSV preamble
//! labels, file names) before it goes into HTML or SVG.

/// Escape `& < > " '` as character references, so the text is inert in HTML
/// element content, in quoted attribute values and in SVG/XML alike.
/// Control characters other than tab, newline and carriage return (invalid
/// in XML 1.0) are replaced by U+FFFD.
pub fn html_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            '\t' | '\n' | '\r' => out.push(c),
            c if c.is_control() => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_in_a_label_is_inert() {
        let s = html_escape("<script>alert('x')</script>");
        assert_eq!(s, "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;");
        assert!(!s.contains('<') && !s.contains('>'));
    }

    #[test]
    fn attribute_breakout_and_ampersands() {
        assert_eq!(html_escape("\" onload=\"x"), "&quot; onload=&quot;x");
        assert_eq!(html_escape("a & b &amp;"), "a &amp; b &amp;amp;");
    }

    #[test]
    fn plain_and_unicode_text_unchanged() {
        assert_eq!(
            html_escape("Michelin 165/70R13, 2 bar — kθ"),
            "Michelin 165/70R13, 2 bar — kθ"
        );
        assert_eq!(html_escape("a\u{0}b\u{1b}c"), "a\u{FFFD}b\u{FFFD}c");
        assert_eq!(html_escape(""), "");
    }
}
