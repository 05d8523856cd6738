//! The text of the XML files fmu-build writes (SSP, OSP): every name in them that is not a
//! literal of this crate goes through [`escape`] (attribute values and element text) or
//! [`comment`], since a hull of one's own brings its own model, variable and file names.

/// Refuses a character that an XML 1.0 document cannot hold, not even as a character
/// reference: the C0 controls but tab, line feed and carriage return, and U+FFFE, U+FFFF
/// (Rust strings hold no surrogates).
fn check(s: &str) -> Result<(), String> {
    match s.chars().find(|&c| (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || c == '\u{FFFE}' || c == '\u{FFFF}') {
        Some(c) => Err(format!("the name {s:?} holds U+{:04X}, a character no XML 1.0 file can carry: rename it", c as u32)),
        None => Ok(()),
    }
}

/// `s` as an attribute value (between `"` or `'`) or as element text: `&`, `<`, `>`, `"`, `'`
/// as entities, tab, line feed and carriage return as character references (an attribute value
/// keeps them so, where a parser would turn them into spaces); an error for a character XML 1.0
/// cannot carry.
pub fn escape(s: &str) -> Result<String, String> {
    check(s)?;
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c => out.push(c),
        }
    }
    Ok(out)
}

/// `s` as the text of a comment, which knows no references: every `--` (which would end or
/// break it) becomes `- -`, and a final `-` gets a space after it.
pub fn comment(s: &str) -> Result<String, String> {
    check(s)?;
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c == '-' && out.ends_with('-') {
            out.push(' ');
        }
        out.push(c);
    }
    if out.ends_with('-') {
        out.push(' ');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_the_markup_and_keeps_the_white_space() {
        assert_eq!(escape(r#"Hull" evil="1 & <R&D> 'v2'"#).unwrap(), "Hull&quot; evil=&quot;1 &amp; &lt;R&amp;D&gt; &apos;v2&apos;");
        assert_eq!(escape("a\tb\nc\rd").unwrap(), "a&#9;b&#10;c&#13;d");
        assert_eq!(escape("Rumpf ø 船体 \u{85}").unwrap(), "Rumpf ø 船体 \u{85}");
    }

    #[test]
    fn refuses_what_xml_cannot_carry() {
        for bad in ["Hull\u{0}", "Hull\u{1}", "north\u{1b}[0m", "\u{FFFE}", "x\u{FFFF}"] {
            let err = escape(bad).unwrap_err();
            assert!(err.contains(&format!("{bad:?}")) && err.contains("XML 1.0"), "{err}");
            assert!(comment(bad).is_err());
        }
    }

    #[test]
    fn a_comment_never_holds_two_dashes() {
        assert_eq!(comment("a -- b --- c-").unwrap(), "a - - b - - - c- ");
        assert_eq!(comment("x -> y").unwrap(), "x -> y");
    }
}
